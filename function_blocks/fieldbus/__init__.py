"""Function blocks that talk to fieldbus devices through driver-declared variables."""
