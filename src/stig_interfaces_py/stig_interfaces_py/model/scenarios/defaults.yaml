# Every parameter of a run, with its unit and the reason for its value.
# A scenario file (shipped, or your own passed to --scenario FILE) overrides
# any subset of these keys; a key that is not here is an error.
scenario: crossing      # kind of run: crossing = pure collision avoidance (antipodal swaps); firefighting = the paper's mission
drones: 100             # N, swarm size (paper section 3)
speed: 10.0             # m/s, cruise speed v (paper Table 1, row 2)
freq: 30.0              # Hz, signal sampling and control frequency f (paper Table 1)
max_sim_time: 300.0     # s, the run stops here if it has not finished
seed: 0                 # seeds the start jitter, and U when swarm.stochastic is true
domain_size: 100.0      # m, side of the square domain (paper section 3); in 3D, of the cube
dimensions: 2           # 2: the paper's plane, drones at one flight altitude reading a 3 x 3 stencil; 3: drones in a volume reading a 3 x 3 x 3 stencil (the paper's future work)

swarm:
  inertia: 0.7          # w; the paper gives none: 0.7 gives a damped, smooth approach (phi in the oscillatory band)
  u: 0.5                # U in phi = phi_lo + U (phi_hi - phi_lo); 0.5 makes the paper's runs deterministic
  stochastic: false     # true: U ~ Uniform(0, 1) per drone, component and step, from a stream seeded by (seed, drone id)
  k_ca: 0.7             # weight of the repulsor in the modified attractor (paper)
  k_sigma: 1000.0       # gain on the signal gradient (paper)
  r_ref: 0.1            # m, emitter radius, below the drone size as the paper advises; sets the reach of the repulsion; fitted to the paper's Table 1 / Figure 1, see docs/calibration (0.05-0.15 m screened)
  stencil_dx: 0.1       # m, stencil spacing: well below the inter-drone spacing, so the stencil samples the local gradient
  collision_distance: 0.6  # m, centre distance at which two drones touch: 0.3 m radius, a small quadcopter with its props; fitted to the paper's Table 1 / Figure 1, see docs/calibration (0.3-1.0 m screened; 0.5 m before)
  collision_count: pair_ticks  # what C counts: pair_ticks, every tick a pair spends in contact, as a simulation that tests each pair's distance at each step counts; onsets: a contact once however long. Fitted to the paper's Table 1 / Figure 1, see docs/calibration (onsets before)
  altitude: 10.0        # m, flight altitude; a landed drone is at altitude 0
  altitude_band_m: 10.0 # m, (dimensions: 3, mission) the drones' cruise altitudes spread over altitude +- band / 2: 5-15 m, above the flames' plume and below 120 m rules
  avoidance: stigmergy  # collision-avoidance rule: stigmergy (the paper's); the baselines none (p* = p), and orca, potential_field, separation (which know their neighbours: in-process engine only); or another installed rule, or module:factory (docs/plugins.md)

# What a drone reads of the field (the paper's future work: uncertainty). The
# defaults are the paper's exact, instantaneous samples of a free-space field.
signal:
  hears_itself: true        # the field a drone reads holds its own emission (paper eq. 4, which adds no gradient to exact readings); false: its receiver filters out its own transmitter and reads the others' only
  path_loss_exponent: 2.0   # n in sigma_m = (r_ref / d)^n; 2 is free space (paper eq. 4), 2.7-3.5 urban, up to 4-6 indoors
  shadowing_db: 0.0         # standard deviation of log-normal shadowing on each reading, dB; real RSSI: 2-6 dB
  quantisation_db: 0.0      # RSSI step, dB (a reading rounds to a multiple); 0: exact; real receivers: 0.5-1 dB
  sensitivity_db: -200.0    # a reading below this reads nothing (0); 0 dB is one emitter at r_ref; -200: below any field
  delay_ticks: 0            # a drone steers by the reading of this many ticks before

# How a drone flies to the point its controller commands (the paper's future
# work: flight dynamics).
dynamics:
  model: kinematic          # kinematic: it is there one period later (the paper's); point_mass: its velocity follows the command with a time constant and a maximum acceleration
  time_constant_s: 0.1      # s, first-order velocity response (point_mass); small multirotors: 0.05-0.3 s
  max_acceleration_m_s2: 20.0  # m/s2 (point_mass); about 2 g, a quick multirotor

# The collision-avoidance rules' own settings, a section per rule; the rule
# that swarm.avoidance names reads its own. A rule of another package reads
# a section its scenario adds here, and checks it (docs/plugins.md).
avoidance_settings:
  # ORCA (orca), which knows the positions and velocities of the drones
  # within its sensing radius; its max speed is v.
  orca:
    sensing_radius_m: 10.0  # m, well beyond the reach of the stigmergic repulsion (about 1 m); covers two drones closing at 2 x 20 m/s over the time horizon
    time_horizon_s: 0.25    # s, ORCA keeps a drone clear of its neighbours for this long: several control periods, short enough not to freeze the crowds at the slots
    max_neighbours: 10      # neighbours each drone considers, nearest first
    radius_m: 0.35          # m, half the collision distance plus a 5 cm margin for the discrete steps
  # Khatib's artificial potential field (potential_field): pushed off each
  # drone sensed at d < rho_0 by gain (1/d - 1/rho_0) / d^2.
  potential_field:
    sensing_radius_m: 3.0   # m, rho_0, the limit distance of the potential's influence: at 3 m the stigmergic push, about 13.3 m^3 / d^3, is 0.5 m, so beyond it neither rule steers much
    gain: 13.3              # m^3, eta: close up the push is eta / d^3, the stigmergic rule's k_sigma (2/3) 2 r_ref^2 / d^3 (eq. 5's 2/3 of the gradient of (r_ref / d)^2), so the two differ in what they sense, not in how hard they push
  # Reynolds' separation (separation): pushed off each drone sensed at
  # d < radius by gain / d.
  separation:
    sensing_radius_m: 3.0   # m, the boids' neighbourhood: the potential field's radius, for the same sensing
    gain: 13.3              # m^2, the push at 1 m is the stigmergic rule's (13.3 m); it falls as 1 / d, slower than the others' 1 / d^3

crossing:
  radius: 45.0          # m, outer ring of starts, centred in the domain
  spacing: 2.5          # m, least start spacing along a ring and between rings (about 4x the collision distance)
  disc_drones: 0        # > 0: the drones fly as independent crossings of at most this many each, on discs of the radius and spacing above laid side by side on a square grid (pitch 2 (radius + 2 spacing)), so density stays that of one disc whatever N; 0: one crossing of all the drones
  jitter: 0.2           # m, seeded random offset of every start and goal: breaks the perfect symmetry of the swap
  arrival_tolerance: 1.0  # m, distance to its goal at which a drone lands: the repulsion of neighbours still in the air holds a drone a few decimetres off its goal

# The firefighting mission (paper section 3); scenario: firefighting.
mission:
  initialisation_s: 3.0       # s, drones stay docked while the fire burns before they take off (the paper's first phase; short, so T measures the mission)
  water_capacity_kg: 10.0     # kg, hull capacity: the payload of a small firefighting quadcopter
  attractor: pso              # the Search attractor: pso, the paper's (midpoint of the drone's own best and the swarm's, forgetful); spread, this project's earlier rule (own fire, else patrol, then the swarm best plus a per-drone offset)
  pour_rate_kg_s: 20.0        # kg/s released while over a target on fire, at any f: the authors (2018) release the payload as one drop; the usable 7 kg go in 0.35 s, so they land where the drone read fire
  drop_radius_m: 0.5          # m, radius of a drop's footprint on the fuel bed: a drop wets about 1 m^2
  water_temperature_k: 293.15 # K, reservoir water at 20 C
  pour_radius_m: 2.0          # m, a drone this close to its target is over it (pours; checks its best is still hot): neighbours' repulsion holds it a metre or two off
  refill_below: 0.3           # fraction of capacity below which a drone collects water (paper: 30%)
  fire_k: 500.0               # K, a reading at or above this is fire (pour, report): the fire model's ignition temperature, below which nothing burns
  forget_drop_k: 100.0        # K, a reading this far below the recorded best, over the best point, makes the drone forget it (that fire is out)
  memory_s: 20.0              # s, a best its owner has not read hot again for this long is forgotten (the authors' forgetful swarm): a crowd that keeps the owner off its best holds a stale best at most this long; a fire front moves about 0.6 m in it
  reading_radius_m: 0.5       # m, a drone this close to a recorded best reads the fire there: the drop radius; another flying drone that reads no fire there refutes the best for the whole swarm
  battery_range_m: 800.0     # m, flight on a full battery (battery use by distance travelled, as the authors measure it; hovering costs nothing extra): scaled down with the 100 m domain, so a mission exercises recharging
  recharge_below: 0.3         # fraction of range below which a drone flies to recharge: 240 m left, 1.7 domain diagonals
  recharge_s: 10.0            # s on the charging slot for a full charge (a fast charge or battery swap)
  slot_spacing_m: 2.0         # m, spacing of the docking and water slots, one per drone: fitted to the paper's Table 1 / Figure 1, see docs/calibration (the authors' 2018 grids have a 1 m gap, which fits less well: deviance 202 against 149); drones on neighbouring slots do not touch
  slot_tolerance_m: 1.5       # m, distance to a slot that counts as there (refill, charge, land): neighbours' repulsion holds a drone about 1 m off
  dock_origin_m: [2.0, 2.0]   # m, south-west slot of the docking/charging grid (bottom-left corner); the grid is square, ceil(sqrt(N)) slots a side
  reservoir_origin_m: [2.0, 80.0]  # m, south-west slot of the water grid (top-left corner; 10 x 10 slots reach y = 98 m)
  waiting_origin_m: [25.0, 30.0]   # m, south-west point of the waiting area (a square grid of hover points), clear of the dock
  waiting_spacing_m: 3.0      # m, between hover points: hovering neighbours push each other off their points by under 1 m at 3 m
  exploration_margin_m: 5.0   # m, patrol points keep this far from the domain edge
  recruit_spread_m: 20.0      # m, (attractor spread) side of the square around the swarm best over which drones joining a fire spread: about a young fire's size
  quiet_distance_m: 100.0     # m flown at v without a fire report before the fire is believed out (Check): 10 s at 10 m/s; a distance, not a time, because the paper's T falls as 1/v along Table 1 ((T - 60 s) v = 1830-2180 m, rows 2-7)
  check_distance_m: 550.0     # m the swarm patrols in Check (time = distance / v: 55 s at 10 m/s) for new hot spots: five and a half domain widths; fitted to the paper's Table 1 / Figure 1 (T of the 7 rows; 500-1000 m screened), see docs/calibration
  landed_s: 60.0              # s after the last landing before the mission ends (paper: one more minute)
  landing_priority: 6         # drones landing at once, nearest the dock first (paper: six)

# The fire model (stig_fire_sim, src/stig_fire_sim/FIRE_MODEL.md: equations, sources); its grid spans the domain.
fire:
  cell_size_m: 0.5                  # m, resolves the ~3 m flaming front (6 cells; front speed within 1% of converged): 200 x 200 cells
  ambient_temperature_k: 300.0      # K, Ta
  diffusivity_m2_s: 0.01            # m^2/s, k: fitted to the paper's Figure 1 / Table 1 T (fire out between 76 and 127 s at row 2), see docs/calibration; the front then runs at 0.03 m/s, a slow litter fire (Mandel et al. (2008)'s 0.2136 runs 0.16 m/s); the 2018 model of the authors gives no value
  heat_release_k_s: 187.93          # K/s, A of Mandel et al. (2008): heating rate of unburnt fuel at r(T) = 1
  activation_temperature_k: 558.49  # K, B of Mandel et al. (2008)
  cooling_rate_per_s: 9.0906e-3     # 1/s, A C0 of Mandel et al. (2008): convective and radiative losses, linearised
  fuel_burn_rate_per_s: 0.1625      # 1/s, C_S of Mandel et al. (2008)
  ignition_temperature_k: 500.0     # K, onset of pyrolysis of cellulosic fuels: below it nothing burns
  burnout_fuel_fraction: 0.01       # fuel fraction below which a cell counts as burnt out
  wind_m_s: [0.0, 0.0]              # m/s, [vx, vy]: calm, the paper's homogeneous scenario
  ignition_points_m: [[70.0, 70.0], [60.0, 30.0], [30.0, 75.0]]  # m, three ignitions away from the dock and reservoir (paper Figure 1a)
  ignition_radius_m: 5.0            # m, radius of each ignition spot: fitted to the paper's Figure 1 / Table 1 T, see docs/calibration (the paper's Figure 1a shows spots of several metres)
  ignition_spot_temperature_k: 1000.0  # K, temperature of an ignition spot at t = 0
  water_model: mass_average        # what a drop does to the cells under it: mass_average, the authors' (Innocente & Grasso 2018: the node's temperature becomes the mass-weighted average of the payload's and the node's fuel's, and the water leaves); heat_capacity, this project's earlier rule (weighted by heat capacities, the water stays as moisture to evaporate)
  surface_areal_mass_kg_m2: 2.0     # kg/m^2, fuel bed and litter (order 1-3 kg/m^2): the layer whose heat the temperature measures
  surface_specific_heat_j_kg_k: 1500.0  # J/(kg K), dry wood and litter, 1.2-2 kJ/(kg K)

# Wall-clock bounds of the lockstep (stig_interfaces_py/lockstep.py). None of them changes a healthy
# run's result; they bound how long a dead or frozen process holds the others up. The defaults hold on
# a machine several times slower than the ones measured (a tick there takes well under 0.1 s at N = 100).
# When ticks are so slow that resend_after_ticks decides, the hold-up and the timeout grow in
# proportion, so a lost message is always asked again before anyone gives up on it.
lockstep:
  resend_after_s: 0.25        # s, a missing answer is asked for again after this (repeats get the same answer)
  resend_after_ticks: 4.0     # ... or after this many ticks' wall time (moving average), if that is longer
  drone_timeout_s: 5.0        # s, a drone still silent this long after its round began is declared lost
  hold_up_s: 2.5              # s, a drone host gives up on a drone whose input is this late after its others' (half the timeout)
  startup_timeout_s: 300.0    # s, wall time for every drone host to be ready before the missing drones are declared lost
