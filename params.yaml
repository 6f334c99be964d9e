# The project's scenes (DVC params). SI units; angles in degrees where the key says _deg.
# The paper's disks: Villanueva & Epstein (2005), Sec. III; docs/model.md lists its typos and the checks.
# Every key is spelled out (null = the default) so that dvc.yaml can depend on exactly
# the keys each stage reads (pipeline/stages/common.py: STAGE_KEYS).
scenes:
  pseudosteady:   # Figs. 3-7
    model: flexible
    disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
    g: 9.81
    dissipation: {d: [30, 3, 0], beta: 100, rolling_resistance: 0.0, air_viscosity: 0.0}
    initial: {kind: pseudosteady, theta_deg: 20, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 16
    friction: {sign: smooth, width: 1e-7}
    contact: {law: rolling, mu: null, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 1.0, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float64, store: null}
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, natural, contact, rise_fit]
    audio: null
  soft:   # Fig. 8: E halved
    model: flexible
    disk: {E: 96.5e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
    g: 9.81
    dissipation: {d: [30, 3, 0], beta: 100, rolling_resistance: 0.0, air_viscosity: 0.0}
    initial: {kind: pseudosteady, theta_deg: 20, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 8
    friction: {sign: smooth, width: 1e-7}
    contact: {law: rolling, mu: null, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 1.0, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float64, store: null}
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, natural, contact, rise_fit]
    audio: null
  nonsteady:   # Figs. 9-11: omega = -1.5 e_P/I rad/s
    model: flexible
    disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
    g: 9.81
    dissipation: {d: [15, 1.5, 0], beta: 100, rolling_resistance: 0.0, air_viscosity: 0.0}
    initial: {kind: axis_spin, theta_deg: 20, omega: -1.5, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 16
    friction: {sign: smooth, width: 1e-7}
    contact: {law: rolling, mu: null, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 1.0, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float64, store: null}
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, natural, contact, rise_fit]
    audio: null
  conservative:   # no friction, no damping: energy must be conserved
    model: flexible
    disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
    g: 9.81
    dissipation: {d: [0, 0, 0], beta: 0, rolling_resistance: 0.0, air_viscosity: 0.0}
    initial: {kind: pseudosteady, theta_deg: 20, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 10
    friction: {sign: smooth, width: 1e-7}
    contact: {law: rolling, mu: null, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 1.0, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float64, store: null}
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, natural, contact, rise_fit]
    audio: null
  pseudosteady_coulomb:   # the paper's Figs. 3-7 scene under Coulomb contact: does slipping end the motion?
    model: flexible
    disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
    g: 9.81
    dissipation: {d: [30, 3, 0], beta: 100, rolling_resistance: 0.0, air_viscosity: 0.0}
    initial: {kind: pseudosteady, theta_deg: 20, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 16
    friction: {sign: smooth, width: 1e-7}
    contact: {law: coulomb, mu: 0.3, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 1.0, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float64, store: null}
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, contact, rise_fit]
    audio: null
  pseudosteady_plate:   # the paper's Figs. 3-7 scene with the plate's own modes (0,1) and (2,0): is a line locked to psi'?
    model: plate
    disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
    g: 9.81
    dissipation: {d: [30, 3, 0], beta: 100, rolling_resistance: 0.0, air_viscosity: 0.0}
    initial: {kind: pseudosteady, theta_deg: 20, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 16
    friction: {sign: exact, width: 1e-7}   # the smooth law's knee costs the plate 14x (docs/model.md)
    contact: {law: rolling, mu: null, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 1.0, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float64, store: null}
    plate: {modes: [[0, 1], [2, 0]], shape: free, loss_factor: null}
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, contact, rise_fit]
    audio: {kinds: [modal, physical, pitch]}
  toy:   # the commercial Euler's Disk on a mirror, with the dissipation of a real disk (docs/scenes.md)
    model: rigid    # c/R = 0.33: no thin plate; its bending mode (~19 kHz) lies 90x above the highest whirr
    disk: {E: 210e9, rho: 7810, nu: 0.29, R: 0.0375, c: 0.0125}   # AISI 52100 chrome steel, 75 mm, 0.43 kg
    g: 9.81
    dissipation: {d: [0, 0, 0], beta: 0, rolling_resistance: 1.8e-5, air_viscosity: 1.8e-5}
    initial: {kind: pseudosteady, theta_deg: 30, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 150
    friction: {sign: smooth, width: 1e-7}
    contact: {law: rolling, mu: null, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-10, fs: null, theta_min_deg: 0.02, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float32, store: null}
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, contact, rise_fit]
    audio: {kinds: [pitch]}
  coin:   # a US quarter spun on a wooden table, under Coulomb contact (docs/scenes.md)
    model: rigid    # c/R = 0.14: no thin plate; its bending mode lies far above the whirr
    disk: {E: 130e9, rho: 7010, nu: 0.34, R: 0.01213, c: 0.00175}   # 24.26 mm, 1.75 mm, 5.670 g (US Mint)
    g: 9.81
    dissipation: {d: [0, 0, 0], beta: 0, rolling_resistance: 5.0e-5, air_viscosity: 1.8e-5}
    initial: {kind: pseudosteady, theta_deg: 30, b: 0.0, P: [1.0, 1.0], phi_deg: 0, psi_deg: 0, slip: [0, 0]}
    t_end: 20
    friction: {sign: smooth, width: 1e-7}
    contact: {law: coulomb, mu: 0.3, width: 1e-6, stick: exact, mu_kinetic: null}
    solver: {rtol: 1e-11, fs: null, theta_min_deg: 0.02, max_steps: 20000000, method: auto, max_memory_mb: 4096,
             precision: float32, store: null}   # rtol: sliding's energy budget closes to 3e-9 (2.7e-8 at 1e-10)
    plate: null
    mu: [0.2, 0.3, 0.5]
    analysis: [forced, contact, rise_fit]
    audio: {kinds: [pitch]}
