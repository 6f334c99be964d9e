# simulate -> analyze -> render -> report per scene of params.yaml, then the index page with the
# material comparisons. Each stage calls the euler-disk CLI only and depends on exactly the scene keys it
# reads (pipeline/stages/common.py: STAGE_KEYS), so an analysis setting reruns analyze and report,
# and simulate only for the analysis list, which model: auto reads (its trajectory is the same
# unless the choice changes). `euler-disk run` does the same without DVC. A stage's code deps are the modules its
# module (pipeline/stages/<stage>.py) reaches through imports, the same that euler-disk run's input digest
# reads (pipeline/_sources.py); tests/test_dvc.py checks them and prints the list when they disagree.
stages:
  simulate:
    foreach: ${scenes}
    do:
      cmd: euler-disk simulate ${key} -o data/${key} -q
      deps:
        - pipeline/__init__.py
        - pipeline/_numba_cache.py
        - pipeline/_sources.py
        - pipeline/integrate
        - pipeline/io.py
        - pipeline/model_choice.py
        - pipeline/physics
        - pipeline/scene.py
        - pipeline/schema
        - pipeline/simulation.py
        - pipeline/stages/__init__.py
        - pipeline/stages/common.py
        - pipeline/stages/simulate.py
      params:
        - scenes.${key}.model
        - scenes.${key}.disk
        - scenes.${key}.g
        - scenes.${key}.dissipation
        - scenes.${key}.initial
        - scenes.${key}.t_end
        - scenes.${key}.friction
        - scenes.${key}.contact
        - scenes.${key}.solver
        - scenes.${key}.plate
        - scenes.${key}.analysis   # model: auto reads the analysis list (pipeline/model_choice.py)
      outs:
        - data/${key}/trajectory.npz
      metrics:
        - data/${key}/run.json:
            cache: false
  analyze:
    foreach: ${scenes}
    do:
      cmd: euler-disk analyze data/${key} --scene ${key}
      deps:
        - data/${key}/trajectory.npz
        - data/${key}/run.json
        - pipeline/__init__.py
        - pipeline/_numba_cache.py
        - pipeline/_sources.py
        - pipeline/analysis/__init__.py
        - pipeline/analysis/contact.py
        - pipeline/analysis/frequencies.py
        - pipeline/analysis/measure.py
        - pipeline/analysis/modes.py
        - pipeline/analysis/natural.py
        - pipeline/analysis/rise.py
        - pipeline/analysis/spectral.py
        - pipeline/integrate/__init__.py
        - pipeline/integrate/linalg.py
        - pipeline/integrate/rk.py
        - pipeline/integrate/tableaus.py
        - pipeline/io.py
        - pipeline/model_choice.py
        - pipeline/physics/__init__.py
        - pipeline/physics/coordinates.py
        - pipeline/physics/dynamics.py
        - pipeline/physics/free_plate.py
        - pipeline/physics/friction.py
        - pipeline/physics/initial.py
        - pipeline/physics/kinematics.py
        - pipeline/physics/linearize.py
        - pipeline/physics/modes.py
        - pipeline/physics/parameters.py
        - pipeline/physics/resistance.py
        - pipeline/scene.py
        - pipeline/schema
        - pipeline/stages/__init__.py
        - pipeline/stages/analyze.py
        - pipeline/stages/common.py
      params:
        - scenes.${key}.mu
        - scenes.${key}.analysis
      outs:
        - data/${key}/analysis.npz
      metrics:
        - data/${key}/analysis.json:
            cache: false
      plots:
        - data/${key}/tracks.csv:
            cache: false
            x: t
            y: f_forced
  render:
    foreach: ${scenes}
    do:
      cmd: euler-disk render data/${key} --scene ${key} -q
      deps:
        - data/${key}/trajectory.npz
        - data/${key}/run.json
        - data/${key}/analysis.npz
        - data/${key}/analysis.json
        - pipeline/__init__.py
        - pipeline/_numba_cache.py
        - pipeline/_sources.py
        - pipeline/analysis/__init__.py
        - pipeline/analysis/contact.py
        - pipeline/analysis/frequencies.py
        - pipeline/analysis/measure.py
        - pipeline/analysis/modes.py
        - pipeline/analysis/natural.py
        - pipeline/analysis/rise.py
        - pipeline/analysis/spectral.py
        - pipeline/audio/__init__.py
        - pipeline/audio/check.py
        - pipeline/audio/renders.py
        - pipeline/audio/settings.py
        - pipeline/audio/synthesis.py
        - pipeline/audio/wav.py
        - pipeline/integrate/__init__.py
        - pipeline/integrate/linalg.py
        - pipeline/integrate/rk.py
        - pipeline/integrate/tableaus.py
        - pipeline/io.py
        - pipeline/model_choice.py
        - pipeline/physics/__init__.py
        - pipeline/physics/coordinates.py
        - pipeline/physics/dynamics.py
        - pipeline/physics/free_plate.py
        - pipeline/physics/friction.py
        - pipeline/physics/initial.py
        - pipeline/physics/kinematics.py
        - pipeline/physics/linearize.py
        - pipeline/physics/modes.py
        - pipeline/physics/parameters.py
        - pipeline/physics/resistance.py
        - pipeline/scene.py
        - pipeline/schema
        - pipeline/stages/__init__.py
        - pipeline/stages/analyze.py
        - pipeline/stages/common.py
        - pipeline/stages/render.py
      params:
        - scenes.${key}.audio
      outs:
        - data/${key}/audio
        - data/${key}/audio.json
  report:
    foreach: ${scenes}
    do:
      cmd: euler-disk report ${key} --no-index
      deps:
        - data/${key}/trajectory.npz
        - data/${key}/run.json
        - data/${key}/analysis.npz
        - data/${key}/analysis.json
        - data/${key}/audio
        - data/${key}/audio.json
        - pipeline/__init__.py
        - pipeline/_numba_cache.py
        - pipeline/_sources.py
        - pipeline/analysis/__init__.py
        - pipeline/analysis/contact.py
        - pipeline/analysis/frequencies.py
        - pipeline/analysis/natural.py
        - pipeline/analysis/rise.py
        - pipeline/analysis/spectral.py
        - pipeline/integrate/__init__.py
        - pipeline/integrate/linalg.py
        - pipeline/integrate/rk.py
        - pipeline/integrate/tableaus.py
        - pipeline/io.py
        - pipeline/model_choice.py
        - pipeline/physics/__init__.py
        - pipeline/physics/coordinates.py
        - pipeline/physics/dynamics.py
        - pipeline/physics/free_plate.py
        - pipeline/physics/friction.py
        - pipeline/physics/initial.py
        - pipeline/physics/kinematics.py
        - pipeline/physics/linearize.py
        - pipeline/physics/modes.py
        - pipeline/physics/parameters.py
        - pipeline/physics/resistance.py
        - pipeline/report/__init__.py
        - pipeline/report/figures.py
        - pipeline/scene.py
        - pipeline/schema
        - pipeline/stages/__init__.py
        - pipeline/stages/common.py
        - pipeline/stages/report.py
      outs:
        - reports/${key}
  index:
    cmd: euler-disk report --index-only
    deps:
      - data
      - pipeline/__init__.py
      - pipeline/_numba_cache.py
      - pipeline/_sources.py
      - pipeline/analysis/__init__.py
      - pipeline/analysis/contact.py
      - pipeline/analysis/frequencies.py
      - pipeline/analysis/material.py
      - pipeline/analysis/natural.py
      - pipeline/analysis/rise.py
      - pipeline/analysis/spectral.py
      - pipeline/integrate/__init__.py
      - pipeline/integrate/linalg.py
      - pipeline/integrate/rk.py
      - pipeline/integrate/tableaus.py
      - pipeline/io.py
      - pipeline/model_choice.py
      - pipeline/physics/__init__.py
      - pipeline/physics/coordinates.py
      - pipeline/physics/dynamics.py
      - pipeline/physics/free_plate.py
      - pipeline/physics/friction.py
      - pipeline/physics/initial.py
      - pipeline/physics/kinematics.py
      - pipeline/physics/linearize.py
      - pipeline/physics/modes.py
      - pipeline/physics/parameters.py
      - pipeline/physics/resistance.py
      - pipeline/report/__init__.py
      - pipeline/report/claims.py
      - pipeline/report/figures.py
      - pipeline/report/html.py
      - pipeline/scene.py
      - pipeline/schema
      - pipeline/stages/__init__.py
      - pipeline/stages/common.py
      - pipeline/stages/compare.py
      - pipeline/stages/index.py
      - pipeline/stages/report.py
    outs:
      - reports/index.html
      - reports/index.json
      - reports/compare
    metrics:
      - reports/claims.json:
          cache: false

# The paper's claim per shipped scene of params.yaml (analyze's tracks.csv; a stage's own plot
# takes one column): the forced frequency of the vibration against psi' and phi' and against the
# model's prediction, and the natural frequency against its prediction, Hz. `dvc plots show`.
plots:
  - forced_frequency:
      x: t
      y_label: Hz
      y:
        data/pseudosteady/tracks.csv: &forced [f_forced, psidot_hz, phidot_hz, f_wobble_pred]
        data/soft/tracks.csv: *forced
        data/nonsteady/tracks.csv: *forced
        data/conservative/tracks.csv: *forced
        data/pseudosteady_coulomb/tracks.csv: *forced
        data/pseudosteady_plate/tracks.csv: *forced
        data/toy/tracks.csv: *forced
        data/coin/tracks.csv: *forced
  - natural_frequency:
      x: t
      y_label: Hz
      y:
        data/pseudosteady/tracks.csv: &natural [f_natural, f_natural_pred, f_natural_stick_pred]
        data/soft/tracks.csv: *natural
        data/nonsteady/tracks.csv: *natural
        data/conservative/tracks.csv: *natural
