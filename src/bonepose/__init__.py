"""bonepose."""
