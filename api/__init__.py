"""motionhub api."""
