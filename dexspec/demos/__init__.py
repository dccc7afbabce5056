"""Demonstrations: the MCAP demo format DAPG reads, the scripted controllers and demo generation in simulation."""
