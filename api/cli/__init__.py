"""motionhub api/cli."""
