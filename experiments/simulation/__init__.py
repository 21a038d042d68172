"""Closed-loop force-tracking simulation of the seed paper's Sec. 5: signals (:mod:`~experiments.simulation.signals`),
the loop and its metrics (:mod:`~experiments.simulation.closed_loop`), the compiled Radau kernels
(:mod:`~experiments.simulation.kernels`, array layout in :mod:`~experiments.simulation.layout`) and the
``solve_ivp`` reference integrator (:mod:`~experiments.simulation.reference`)."""
