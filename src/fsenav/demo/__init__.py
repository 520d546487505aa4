"""What ``fsenav demo`` (and so ``make demo``) runs."""
