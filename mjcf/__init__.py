"""MJCF model files of sloshsim (installed as the package ``sloshsim.mjcf``; see sloshsim.assets)."""
