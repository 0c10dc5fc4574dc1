# Thesis sec. 6.2, Figs. 6.6-6.7: adaptive saturation control of the steel beam's first
# mode with an unbiased Terfenol-D actuator (the actuator squares: square_output false),
# alpha 0.05 (sign: see below), gamma 3.0, 35.8 mg through the stinger at 18.57 cm.
# docs/adaptive.md has the measurements and the reasoning behind every number here.
#
# Amplitude-dependent frequency: cubic_stiffness 4000 1/m^2 raises f1 by 3/8*k*A^2, 0.9 %
# at the 2.4 mm open-loop tip amplitude. 11.875 Hz is the small-amplitude frequency (the
# thesis's "crude FRF analysis"); the shaker runs at 11.98 Hz, where the beam resonates at
# 35.8 mg (the maximum of the open-loop response found by a "fine-tuned frequency sweep",
# sec. 6.2.1: "we drive the shaker at the natural frequency of the beam"). Saturation needs
# lambda = Omega/2 (eqs. 2.59-2.61), i.e. 5.99 Hz, not half of 11.875 Hz (beam_fixed).
#
# The estimator times the shaker's base-acceleration signal (remapped input): the
# disturbance's own frequency, which the suppressed beam response does not show reliably
# (beam_drift_naive). Doubles keep their decimal point.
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
    duration: 120.0              # the thesis records 120 s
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
