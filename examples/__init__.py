"""Sample measurement files of sloshsim (installed as the package ``sloshsim.samples``; see sloshsim.examples)."""
