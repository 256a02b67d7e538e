"""Package data: scenarios."""
