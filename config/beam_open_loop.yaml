# The steel beam of thesis ch. 6 (sec. 6.2.1), controller off: 35.8 mg at 11.875 Hz
# through the stinger at 18.57 cm, tip accelerometer, unbiased Terfenol-D at 3.02 cm.
# The adaptive experiments (beam_adaptive, beam_fixed) come with issue 9; this file
# exercises the beam model on its own. Doubles keep their decimal point.
/**:
  ros__parameters:
    use_sim_time: true
    sample_rate: 2000.0

plant:
  ros__parameters:
    structure: beam
    modes: 2
    mode_frequencies: [11.875]   # measured (Euler-Bernoulli: 12.18 Hz, see core/beam.py)
    damping_ratios: [0.005]
    excitation_amplitude: 35.8   # mg, shaker level
    excitation_frequency: 11.875
    shaker_moving_mass: 0.5      # kg
    terfenol_coefficient: 1.0    # N/A^2
    cubic_stiffness: 4000.0      # 1/m^2: f rises about 1 % at the 2.4 mm open-loop tip amplitude
    sensor_noise: 0.0005
    duration: 20.0
    seed: 1
    actuator_inputs: [actuator/voltage]

sensor_filter:
  ros__parameters:
    highpass_cutoff: 0.5

saturation_controller:
  ros__parameters:
    frequency: 5.9375
    square_output: false         # the Terfenol-D squares
    gamma: 3.0
    alpha: 0.05
    enabled: false

actuator_driver:
  ros__parameters:
    kind: terfenol
    amplifier_gain: 1.0          # A/V
    input_limit: 3.2             # A rms rating as a current limit
