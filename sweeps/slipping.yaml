# Does slipping end the paper's disk's motion? Its pseudosteady scene rolling and under Coulomb contact
# with mu = 0.2, 0.3, 0.5 (euler-disk sweep sweeps/slipping.yaml; docs/model.md, "Coulomb contact").
base: pseudosteady
params: params.yaml
grid:
  contact:
    - {law: rolling}
    - {law: coulomb, mu: 0.2}
    - {law: coulomb, mu: 0.3}
    - {law: coulomb, mu: 0.5}
outputs: [first_slide_s, first_slide_theta_deg, sliding_fraction, sliding_work_J, stop_reason, t_stop,
          final_precession_hz, min_normal_N, max_friction_ratio]
plot: t_stop
