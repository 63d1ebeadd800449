"""motionhub eval."""
