"""Pictures for people: house maps, sensor frames, agent maps and videos.

Everything here reads state and never changes it; matplotlib runs on its Agg backend only.
"""
