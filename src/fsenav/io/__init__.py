"""Small file-writing helpers shared by every module that writes results."""
