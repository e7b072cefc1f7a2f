"""Trail maps (package data): one text row per grid row, 1 = pellet."""
