"""acrobotctl: reproduce, check and extend Murray & Hauser (1991), *A Case Study in
Approximate Linearization: The Acrobot Example* (UCB/ERL M91/46)."""

__version__ = "0.1.0"
