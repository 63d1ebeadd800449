"""motionhub model_zoo."""
