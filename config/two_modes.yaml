# Thesis sec. 5.3.3 (Figs. 5.17-5.20): simultaneous control of the first two modes.
# The shaker drives both: 5.2 mg at 17.9 Hz (1st bending) and 958 mg at 36.8 Hz
# (1st torsion, reached through the fixture's rocking, excitation_roll); one strain
# gage; one controller and one PZT pair per mode, in namespaces /mode1 and /mode2.
# Each namespaced controller reads the shared /sensor/feedback (graph_specs remaps
# inputs whose producer has no instance in the namespace to the root).
# A third, uncontrolled tone at 18.9 Hz (1 mg) tests the filtering property of
# Fig. 5.20: summary.json reports its level change as tone_change_db.
# xi: the thesis gives none for this experiment. In this package's units the
# saturation level of eq. 2.59 is 4*xi/(alpha*lambda); with the thesis's
# alpha = 0.015, xi = 0.05 leaves mode 1 at 14 dB, and xi = 0.008 (just below the
# thesis's 0.01-0.1 range) gives the thesis's ~30 dB (docs/reproduction.md).
/**:
  ros__parameters:
    use_sim_time: true
    sample_rate: 2000.0

plant:
  ros__parameters:
    structure: plate
    modes: 6
    mode_frequencies: [17.9, 36.8]       # measured (sec. 5.1)
    damping_ratios: [0.005]
    excitation_amplitude: 5.2            # mg at 17.9 Hz
    excitation_frequency: 17.9
    tone_amplitudes: [958.0, 1.0]        # mg: mode 2, and the 18.9 Hz test tone
    tone_frequencies: [36.8, 18.9]
    excitation_roll: 0.01                # 1 % rocking of the fixture drives the torsion mode
    # mode-1 pair at the root centre, mode-2 pair at the root corner (Table 4.1)
    patches: [0.05, 1.35, 4.125, 4.875, 0.05, 1.35, 0.225, 0.975]
    actuator_inputs: [/mode1/actuator/voltage, /mode2/actuator/voltage]
    sensor_noise: 0.0005
    duration: 120.0
    seed: 1

sensor_filter:
  ros__parameters:
    lowpass_cutoff: 200.0
    lowpass_order: 4
    highpass_cutoff: 0.5
    output_gain_db: 20.0

/mode1/saturation_controller:
  ros__parameters:
    alpha: 0.015
    gamma: 1.0
    xi: 0.008
    frequency: 8.95
    enabled: false
    enable_at: 20.0
    disable_at: -1.0
    initial_displacement: 0.1

/mode2/saturation_controller:
  ros__parameters:
    alpha: 0.015
    gamma: 1.0
    xi: 0.008
    frequency: 18.4
    enabled: false
    enable_at: 20.0
    disable_at: -1.0
    initial_displacement: 0.1

/mode1/actuator_driver:
  ros__parameters:
    kind: pzt
    amplifier_gain: 20.0
    input_limit: 10.0

/mode2/actuator_driver:
  ros__parameters:
    kind: pzt
    amplifier_gain: 20.0
    input_limit: 10.0
