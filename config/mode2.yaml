# Thesis sec. 5.3.2 (Fig. 5.12): control of the first torsion mode.
# Measured mode-2 frequency 36.8 Hz; alpha = 0.03, gamma = 0.1, initial
# controller displacement 0.3 V. The torsion mode is reached by the shaker
# through the fixture's rocking (excitation_roll); the thesis gives the drive as
# 1.12 V of shaker signal, not in mg, so the level here is the two-mode
# experiment's 958 mg. PZT pair at the root corner, the gain maximum of mode 2
# (Table 4.1; plate-saturation placement --modes 2). xi: see two_modes.yaml.
/**:
  ros__parameters:
    use_sim_time: true
    sample_rate: 2000.0

plant:
  ros__parameters:
    structure: plate
    modes: 6
    mode_frequencies: [17.9, 36.8]
    damping_ratios: [0.005]
    excitation_amplitude: 958.0
    excitation_frequency: 36.8
    excitation_roll: 0.01
    patches: [0.05, 1.35, 0.225, 0.975]
    sensor_noise: 0.0005
    duration: 100.0
    seed: 1

sensor_filter:
  ros__parameters:
    highpass_cutoff: 0.5

saturation_controller:
  ros__parameters:
    alpha: 0.03
    gamma: 0.1
    xi: 0.008
    frequency: 18.4
    enabled: false
    initial_displacement: 0.3
    initial_velocity: 0.0
    enable_at: 5.0
    disable_at: 90.0

actuator_driver:
  ros__parameters:
    kind: pzt
    amplifier_gain: 20.0
    input_limit: 10.0
