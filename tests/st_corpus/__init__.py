"""Cross-check of the ST compiler on programs re-typed from other compilers' test suites."""
