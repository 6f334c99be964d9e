"""Studies of the integrator and the model: the work-precision benchmark (``bench``), the
stability study (``stress``) and parameter sweeps (``sweep``)."""
