"""cosim: SUMO co-simulation of a HOCLF-HOCBF-QP ego vehicle for bicyclist-safety research."""

__version__ = "0.1.0"
