# gearbox_monitor default configuration: the herringbone gear-shaft-bearing system of the paper
# (Table 1: shafts, gears, material; Table 2: bearings). Engineering units at this edge, visible in
# every key name; the code converts them to SI through `crate::units`.
model:
  material:
    youngs_modulus_gpa: 210.0      # Table 1
    poisson_ratio: 0.3             # Table 1
    # Assumption: density of steel; the paper does not print it.
    density_kg_m3: 7850.0
  # Proportional shaft damping C = γ·K_shaft (paper §2.1, γ = 1e-5 s).
  shaft_damping_gamma_s: 1.0e-5

  # Table 1, segments from left to right. The helix segments are the two halves of each herringbone
  # member (1-based indices into the lists); their tip-diameter cylinders carry the gear-body mass.
  pinion:
    teeth: 46
    face_width_mm: 205.0
    diameters_mm: [410, 200, 240, 200, 240, 200, 300, 364, 300, 364, 300, 200, 240, 120, 195]
    lengths_mm: [105, 113, 24, 31, 25, 237, 15, 205, 100, 205, 15, 290, 30, 23, 17]
    helix_segments: [8, 10]
  gear:
    teeth: 93
    face_width_mm: 200.0
    diameters_mm: [290, 250, 723, 630, 723, 360, 250, 360, 290, 250, 290, 250, 548]
    lengths_mm: [24, 313, 200, 100, 200, 40, 200, 15, 41, 17, 24, 250, 548]
    helix_segments: [3, 5]

  gear_pair:
    normal_module_mm: 7.0               # Table 1
    normal_pressure_angle_deg: 25.0     # Table 1
    helix_angle_deg: 23.38              # Table 1
    # Assumption: the gear sits along +y from the pinion (angle of the pinion→gear centre line from +x
    # toward +y); this puts the line of action mostly along x, the direction the paper analyses.
    centre_line_angle_deg: 90.0
    # Assumption: the pinion turns counter-clockwise about +z; this picks the side of the line of action.
    pinion_rotation: ccw

  mesh:
    # Herringbone = two opposite-hand helical meshes, one at each helix centre, each with half of k and c.
    model: herringbone
    # Nodes are added at the helix centres and the meshes attach there; `nearest` adds none and
    # attaches each mesh at the nearest existing node through a rigid arm (a plain shaft layout, as ROSS).
    contact_nodes: helix_centres
    # Paper §2.2.2: mean normal mesh stiffness over the mesh cycle (Fig. 5).
    stiffness_n_per_mm: 2.28e7
    # Assumption: mesh damping is not in the paper; damping ratio 0.05 on the equivalent torsional mass
    # m_e = J_p J_g / (J_p r_bg² + J_g r_bp²) of the gear bodies (helix segments and the gap between).
    damping:
      damping_ratio: 0.05

  # Table 2 (DyRoBeS), constant over speed. Assumption: c_xy := c_yx (the printed ×10⁵ is a typo for ×10²).
  # Assumption on positions (not in the paper): journals at the centres of plain Ø200 (pinion) and Ø250
  # (gear) segments, one each side of the herringbone member. Of the candidates (pinion 2, 4, 6 | 12;
  # gear 2 | 7, 10, 12) the outer pair — pinion 2 and 12, gear 2 and 12 — reproduces the paper's
  # critical speeds best (5804/5924/6832/9352/11228/13520 vs 5709/5929/7603/9217/11619/12135 r/min) and
  # leaves no bearing-less 1 t overhang (gear segment 13, Ø548×548) — the inner gear journal 7 puts a
  # ~50 Hz mode under it. Move them here to compare.
  bearings:
    - name: bearing 1
      shaft: pinion
      z_mm: 161.5                  # centre of pinion segment 2 (105–218 mm)
      coefficients: &pinion_bearing
        constant:
          k_n_per_mm: { xx: 5.859e5, xy: 1.194e5, yx: -1.093e5, yy: 8.763e5 }
          c_ns_per_mm: { xx: 1.015e3, xy: -7.841e2, yx: -7.841e2, yy: 3.259e3 }
    - name: bearing 2
      shaft: pinion
      z_mm: 1220.0                 # centre of pinion segment 12 (1075–1365 mm)
      coefficients: *pinion_bearing
    - name: bearing 3
      shaft: gear
      z_mm: 180.5                  # centre of gear segment 2 (24–337 mm)
      coefficients: &gear_bearing
        constant:
          k_n_per_mm: { xx: 6.968e5, xy: -1.480e5, yx: -8.701e5, yy: 5.709e5 }
          c_ns_per_mm: { xx: 1.849e3, xy: -1.714e2, yx: -1.714e2, yy: 3.241e3 }
    - name: bearing 4
      shaft: gear
      z_mm: 1299.0                 # centre of gear segment 12 (1174–1424 mm)
      coefficients: *gear_bearing

  # Assumption: the paper's "node 11" is the 11th segment-boundary node of the pinion from the left,
  # the outer edge of its second helix; it stays at this physical position when the mesh is refined.
  monitored:
    label: node 11
    shaft: pinion
    z_mm: 1060.0

  # Refinement: no element longer than this; 100 mm (354 DOF) keeps the first 8 frequencies within 0.5 % of a
  # mesh twice as fine (tests/it/model.rs).
  max_element_length_mm: 100.0

response:
  # Assumption (docs/design.md §Model): the paper's critical speeds and its sweep around 5929 r/min
  # read most simply as order 1 — once per pinion revolution, e.g. runout-induced transmission
  # error.
  excitation:
    transmission_error:
      amplitude_um: 10.0   # Assumption: the paper gives no transmission-error amplitude.
      order: 1.0           # ω = order·Ω; the mesh order is z_p = 46.
  # The paper studies the x direction of node 11 (the `monitored` point above).
  output_direction: x
  # Paper Fig. 9: the region around the third critical speed, 5929 r/min.
  paper_range_rpm: { start: 5600, stop: 6100, count: 501 }
  # The whole operating range, through all the paper's critical speeds up to 12135 r/min.
  operating_range_rpm: { start: 500, stop: 15000, count: 1451 }

# The speed-indexed surrogate the node serves (docs/design.md §Surrogate and node): one PCE of the
# monitored amplitude per grid speed, interpolated between speeds (monotone cubic in log-amplitude);
# the grid is bisected where interpolation would err, which puts the extra speeds around the
# resonances.
surrogate:
  speed_range_rpm: { start: 500, stop: 15000 }   # a query outside is flagged, never extrapolated
  initial_count: 60
  tolerance: 0.005     # relative error allowed at an interval's midpoint (mean, lower, upper)
  max_count: 400
  degree: 6            # the paper's order
  oversampling: 3.0    # samples = 3 × terms (docs/design.md §Uncertainty: 2× misses bounds near resonance)
  fit: amplitude       # or reciprocal_square (fit 1/|X|², nearly polynomial near a resonance)
  bounds: interval     # or { quantile: { lo: 0.025, hi: 0.975, draws: 4000 } }
  seed: 20240601
  # Where a grid speed's fit is poor — corrected LOO error above loo_tolerance, or its RMS LOO error
  # above bound_tolerance × the band's lower bound (near a resonance or antiresonance that the box
  # sweeps, the mesh order's above all) — that speed is fitted again as 1/|X|² with the degree
  # chosen by corrected LOO (docs/design.md §Uncertainty); `none` keeps the first fit.
  remedy: { reciprocal_square: { loo_tolerance: 1.0e-4, bound_tolerance: 1.0e-3, max_degree: 12 } }

# Calibration to the watched machine (docs/calibration.md): Bayesian updating of the excitation
# level, the three scales and the noise from healthy telemetry, by `gearbox_monitor calibrate` or
# by the node's commissioning (`node.calibration.commissioning: learn`). The scales' priors are the
# `node.uncertain` boxes below; the excitation level and the noise get the log-uniform ranges here.
calibration:
  data:
    bin_width_rpm: 10      # samples are gathered in speed bins this wide
    max_bins: 24           # ... and pooled into at most this many for the likelihood
    min_samples: 400       # a healthy recording needs at least this many samples,
    min_span_rpm: 400      # ... spanning at least this many r/min,
    min_bins: 20           # ... in at least this many bins
    pair_max_age_s: 0.5    # a measurement pairs with the latest speed sample at most this old
    max_gap_s: 2.0         # a longer silence between measurements makes a recording unusable
  priors:
    excitation: { low: 0.25, high: 4.0 }   # factor on response.excitation, log-uniform
    noise: { low: 0.001, high: 0.5 }       # relative measurement noise, log-uniform
  # Affine-invariant ensemble sampler; the likelihood's forward model is a PCE of ln|X| per bin,
  # checked against the exact low-rank solve at the posterior draws (`exact` skips the PCE).
  sampler: { walkers: 32, steps: 3000, burn_in: 1000, draws: 1000, seed: 20261216, forward: pce }
  # Applied only if the residual is within 1.5 × the model-free noise (else the plant shows what
  # the model cannot describe, or a fault), and the chains converged.
  acceptance: { max_misfit: 1.5, bin_test_level: 0.999, max_rhat: 1.05, min_ess: 200 }
  # The calibrated band: these quantiles of the posterior predictive true amplitude, widened by
  # the model's own error.
  band: { lo: 0.005, hi: 0.995 }


# Raw sensor signals (docs/design.md §Order tracking): the sensors whose waveforms the node reads on
# `vibration/waveform`, the computed order tracker (shaft angle from the keyphasor pulses, else from
# the speed), and the monitored channels: one (order, sensor) pair each, with its own surrogate,
# band and alarm, beside the `measured` channel fed on `vibration/measured`.
tracking:
  # Angle-domain resampling at 256 points per revolution, a Hann-windowed DFT per 16 revolutions
  # (order resolution 1/16, lag half a block), blocks overlapping by half; the angle from the
  # keyphasor (`speed`: integrated shaft speed, amplitude only).
  tracker:
    samples_per_revolution: 256
    revolutions_per_block: 16
    overlap: 0.5
    reference: keyphasor
    reference_timeout_s: 1.0
  sensors:
    # Assumption: the model has no housings; both sensors watch the pinion at node 11, in x.
    - { name: probe_x, shaft: pinion, z_mm: 1060.0, direction: x, quantity: displacement }
    - { name: accel_x, shaft: pinion, z_mm: 1060.0, direction: x, quantity: acceleration }
  channels:
    # 1X: the configured load (response.excitation, order 1).
    - { name: order1_x, sensor: probe_x, order: 1, excitation: configured }
    # The gear mesh, z_p = 46: transmission error at 46 × the pinion speed.
    # Assumption: 1 µm of mesh-order transmission error (ground gears: 0.5–2 µm).
    - name: mesh_x
      sensor: accel_x
      order: 46
      excitation: { transmission_error: { amplitude_um: 1.0 } }

# The monitoring node (SI units, as on the wire). Every key is optional; `gearbox_monitor run`
# takes these, then `--params-file`s, then `-p` overrides (as ROS 2 does). The monitored node and
# direction in the predictions are the model's (`model.monitored`, `response.output_direction`).
node:
  node_name: gearbox_monitor
  namespace: /
  hardware_id: gearbox
  speed_unit: rad_per_s  # REP 103; `rpm` for plants that publish r/min
  measurement_type: float64
  max_speed: 3141.59     # speeds above are refused as absurd [rad/s] (30 000 r/min)
  stale_timeout: 2.0     # [s]
  diagnostics_period: 1.0  # [s]
  alarm: { margin: 0.1, on_delay: 0.5, off_delay: 2.0, hysteresis: 0.05, latching: false }
  # The early warning (docs/design.md §Detection): a two-sided CUSUM on the residual of each
  # measurement. false_alarm_interval [s] at sample_rate [Hz] sets its threshold (31557600 s: one
  # year); design_shift [noise σ]; coverage of the published band of the measurement;
  # nuisance_coverage of the band's own error it allows for; prior_noise: the noise on the
  # uncalibrated band; learn_samples: measurements to learn the residuals' correlation on;
  # innovation_limit [noise σ]: the most one measurement adds (a lone spike raises nothing).
  detection: { enabled: true, false_alarm_interval: 31557600.0, sample_rate: 25.0, design_shift: 1.0,
               coverage: 0.95, nuisance_coverage: 0.999, prior_noise: 0.02, learn_samples: 250,
               innovation_limit: 6.0 }
  # The diagnosis of what the early warning raises (docs/design.md §Diagnosis): reference_window
  # [s] of healthy data before the onset, at most max_samples measurements, the first once
  # min_samples followed the onset, a new one every update_interval [s]; each cause a factor within 1 + max_change either way; the size's interval;
  # set_level of the test that says which causes the data cannot tell apart; fit_level of the test
  # that says none explains the change; profile_speeds where the rotor is solved; flat_noise: the
  # noise of a stuck sensor, as a fraction of the measurement noise.
  diagnosis: { enabled: true, reference_window: 30.0, max_samples: 3000, min_samples: 25,
               update_interval: 5.0,
               max_change: 1.0, interval: 0.9, set_level: 0.99, fit_level: 0.999,
               profile_speeds: 16, flat_noise: 0.01 }
  # off | learn; prior | disarmed (the alarm before a calibration); the calibration file.
  calibration: { commissioning: off, uncalibrated_alarm: prior, file: "" }
  # The uncertain parameters: interval [s(1 − ξ), s(1 + ξ)] × the configured nominal. They make
  # the prior band and the calibration's prior boxes.
  uncertain:
    excitation: { scale: 1.0, deviation: 0.0 }   # factor on the configured load; 0 = known load
    mesh_stiffness: { scale: 1.0, deviation: 0.1 }
    bearing_stiffness: { scale: 1.0, deviation: 0.1 }
    bearing_damping: { scale: 1.0, deviation: 0.1 }
