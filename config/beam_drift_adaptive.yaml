# Beyond the thesis (issue 9 item 4): the disturbance's frequency drifts by 3 % over 60 s,
# like a machine changing speed (thesis ch. 1), once beam_adaptive's saturated state
# has settled (60 s after switch-on). The beam's own frequency can drift too
# (mode_frequency_shift, temperature-like). Saturation needs lambda = Omega/2 (eq. 2.59):
# the controller has to follow the excitation, not the beam. Variants (docs/adaptive.md):
#   up-sweep:          --set plant.excitation_sweep_frequency=12.3394
#   beam drifting too: --set plant.mode_frequency_shift=-0.03   (+0.03 with the up-sweep)
# ADAPTIVE, working arrangement: the estimator times the shaker's base-acceleration
# signal (plant/base_acceleration), the disturbance itself. Everything else as in
# beam_adaptive (docs there). Doubles keep their decimal point.
/**:
  ros__parameters:
    use_sim_time: true
    sample_rate: 2000.0

plant:
  ros__parameters:
    structure: beam
    modes: 2
    mode_frequencies: [11.875]   # small-amplitude f1 (Euler-Bernoulli: 12.18 Hz, core/beam.py)
    damping_ratios: [0.005]
    excitation_amplitude: 35.8   # mg, shaker level
    excitation_frequency: 11.98  # resonance at 35.8 mg (backbone at the open-loop amplitude)
    shaker_moving_mass: 0.5      # kg
    terfenol_coefficient: 10.0   # N/A^2: ~0.75 A peak balances the shaker (3.2 A rms rating)
    cubic_stiffness: 4000.0      # 1/m^2: f rises 0.9 % at the 2.4 mm open-loop tip amplitude
    sensor_noise: 0.0005
    duration: 150.0              # open loop to 10 s, control from 10 s, drift 70-130 s, then held
    excitation_sweep_frequency: 11.6206   # -3 % of 11.98 Hz (up: 12.3394)
    excitation_sweep_start: 70.0
    excitation_sweep_duration: 60.0
    mode_frequency_shift: 0.0    # the beam's own drift (e.g. -0.03 with the down-sweep)
    mode_shift_start: 70.0
    mode_shift_duration: 60.0
    seed: 1
    actuator_inputs: [actuator/voltage]

sensor_filter:
  ros__parameters:
    highpass_cutoff: 0.5

frequency_estimator:
  ros__parameters:
    remappings: ['sensor/feedback:=plant/base_acceleration']   # read by graph.py
    hysteresis: 1.0              # mg: floor of the relative hysteresis
    hysteresis_mode: relative
    hysteresis_ratio: 0.2
    prefilter_center: 12.0
    prefilter_bandwidth: 5.0
    snap_timing: centre
    periods_averaged: 4
    min_frequency: 10.0
    max_frequency: 14.0

saturation_controller:
  ros__parameters:
    adaptive: true
    frequency: 5.9375            # half of 11.875 Hz until the first estimate arrives
    min_frequency: 5.5           # controller band (Hz of lambda/2pi): excitations 11-13 Hz
    max_frequency: 6.5
    adaptation_time: 0.0         # apply each estimate on arrival
    square_output: false         # the Terfenol-D squares
    gamma: 3.0
    # |alpha| = 0.05 as in the thesis; the sign follows the loop polarity. The perturbation
    # analysis needs alpha_hat*gamma_hat > 0 for a stable saturated solution (eq. 2.63,
    # alpha_hat = alpha*phi_n/(4 lambda), eq. 2.55); this model's gage on the top face reads
    # negative strain for a positive (upward) deflection and the Terfenol-D pushes upward,
    # so alpha > 0 here makes the controller run away (docs/adaptive.md).
    alpha: -0.05
    xi: 0.05                     # 4*xi/(|alpha|*lambda) = 0.107 V: the thesis's ~30 dB
    enabled: false
    enable_at: 10.0
    disable_at: -1.0
    initial_displacement: 0.1

actuator_driver:
  ros__parameters:
    kind: terfenol
    amplifier_gain: 1.0          # A/V
    input_limit: 3.2             # A: the rms rating used as a current limit
