"""motionhub hub."""
