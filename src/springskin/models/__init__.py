"""Package data: models."""
