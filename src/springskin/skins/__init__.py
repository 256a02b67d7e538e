"""Package data: skins."""
