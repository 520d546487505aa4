"""Small shared types, geometry and the category list used by every other package."""
