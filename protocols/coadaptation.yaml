# yaml-language-server: $schema=coadaptation.schema.json
# The co-adaptation study protocol (paper: "Towards Synergistic Human-Robot Co-Adaptation via Reciprocal
# Feedback for Shared Contact Tasks", section II). Every number that defines the study lives here; the
# schema (coadapt_study/protocol/) validates it on load: `coadapt protocol check protocols/coadaptation.yaml`.
# Units: m, rad, s, N, N m, kg. Sign convention: world frame, +z up; press forces are magnitudes along -z.
name: coadaptation
version: "1"

robot:
  description: example-robot-data/panda   # read from the installed package, never copied
  torque_limits_nm: [87, 87, 87, 87, 12, 12, 12]   # Franka Panda joint torque limits, N m
  tool:                      # rigid tool on the flange: cylindrical shaft + spherical tip
    mass_kg: 0.5
    length_m: 0.2            # flange to tip centre
    shaft_radius_m: 0.015
    tip_radius_m: 0.01
  posture_rad: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785398]   # IK seed (elbow up) for start poses

scene:
  timestep_s: 0.001          # physics step = control tick (1 kHz)
  integrator: implicitfast
  marker_radius_m: 0.012     # red contact sphere
  surface:                   # thick table top; only the tool tip and this surface have contact
    height_m: 0.30           # top surface height
    center_xy_m: [0.45, 0.0]
    half_size_m: [0.35, 0.45, 0.05]
    stiffness: 5000.0        # MuJoCo direct solref (-stiffness, -damping), per unit constraint mass:
    damping: 150.0           # a compliant work surface (stiffer ones make the sliding tip chatter)
    friction: 0.05           # sliding friction tip-surface (0.1 gave stick-slip chatter in Task 2)
    solimp: [0.95, 0.99, 0.001]

controller:                  # operational-space impedance control, eqs. 1-7
  stiffness:                 # K_p diagonal, 1/s^2 (multiplied by Lambda in eq. 2); K_d = 2 zeta sqrt(K_p)
    x: 2500.0
    y: 2500.0
    z: 100.0                 # default; the agent sets z (Tasks 1-3) and x, y (Task 3)
    rotation: 2500.0
  damping_ratio: 1.0         # zeta: critical damping
  null_space:                # eq. 7 gains
    k1: 0.5                  # task-torque minimisation
    k2: 2.0                  # joint-velocity damping, N m s/rad
    k3: 2.0                  # manipulability gradient
    k4: 2.0                  # joint-limit gradient
    k5: 20.0                 # elbow-up term
    elbow_min_height_m: 0.55
  manipulability_threshold: 0.02   # below it Lambda is damped (no NaN at singularities)
  max_damping: 0.05
  max_position_error_m: 0.6        # errors are bounded in norm (smooth, bounded demands); above the tasks'
                                   # z offset (0.4375 m) so the bound never cuts the z spring in contact
  max_orientation_error_rad: 0.5
  divergence_joint_speed_rad_s: 20.0   # faster joints raise SimulationDiverged

tasks:                       # references; z_ref = touching height + z_offset_m
  # THE PAPER'S REGIME (derivation in docs/regime.md; the earlier, easy regime is coadaptation-easy.yaml).
  # The paper reports two converged Task-1 actions that both succeeded (section III, Fig. 5):
  #   PPO-only (k_z 62.04, press 182.98 N), human-guided (k_z 103.10, press 262.67 N).
  # The z stiffness pulls the tool up by Lambda_zz * k_z * z_offset, so contact ~ press - c k_z + b with
  # c = Lambda_zz * z_offset. Both pairs succeed only if they give (about) the same contact force, i.e.
  # c = (262.67 - 182.98) / (103.10 - 62.04) = 1.94 N per unit of k_z. Measured in our plant (one action
  # held for a whole episode, mean contact over the last second): z_offset 0.4375 m gives 68.5 N and 68.2 N
  # for the two pairs (fit c = 1.95, b = +6.4 N, the tool's weight and the table's compliance), so the
  # reference force is that common value, 68 N. Consequences (tested in tests/learning/test_regime.py):
  #   - the untrained policy's mean (press 150 N, k_z 100) gives 150 - 195 + 6 < 0: no contact at all in
  #     Tasks 1-3; PPO gets no force gradient until exploration touches the surface;
  #   - the untrained mean plus the human's full 100 N makes contact at ~62 N, just short of the band:
  #     the human's press is what makes the first contact;
  #   - joint torques stay inside the Panda's limits at the reference (no saturated tick).
  # The paper's Task-2 pairs, held in Task 2 here, give 59.7 N (PPO-only, MAE 10.3 %: succeeds) and 77.5 N
  # (human-guided, MAE 21 %: fails); their own linear fit (c = 2.52, a 14 N reference) disagrees with
  # Task 1's, so one geometry cannot make both succeed; we keep Task 1's for all tasks (docs/regime.md).
  task1:                     # static contact force
    kind: static
    duration_s: 4.0
    reference_force_n: 68.0
    start_xy_m: [0.45, 0.0]
    z_offset_m: 0.4375
    ramp_s: 0.5
    force_ramp_s: 0.2        # the reference force rises smoothly over this time, s
  task2:                     # back and forth along y
    kind: line_y
    duration_s: 6.0
    reference_force_n: 68.0
    start_xy_m: [0.45, 0.0]
    z_offset_m: 0.4375
    amplitude_m: 0.1
    period_s: 6.0
    ramp_s: 0.5
    force_ramp_s: 0.2
  task3:                     # circle in x-y
    kind: circle
    duration_s: 6.0
    reference_force_n: 68.0
    start_xy_m: [0.45, 0.0]
    z_offset_m: 0.4375
    amplitude_m: 0.06
    period_s: 6.0
    ramp_s: 0.5
    force_ramp_s: 0.2

learning:                    # the PPO agent (section II.C)
  agent_rate_hz: 50.0        # agent tick; physics/control runs at 1/timestep_s (1 kHz) in between
  reset_noise_m: 0.0         # uniform x-y jitter of the start point at every reset, m
  command_filter_s: 0.1      # first-order lag of the superposed force/stiffness command (actuation), s
  actions:                   # normalised action [-1, 1] -> linear map onto these ranges
    press_force_n: {low: 0.0, high: 300.0}      # AI z press, N (the human adds 0-100 N)
    stiffness_z: {low: 50.0, high: 150.0}       # K_p,z, 1/s^2
    lateral_force_n: {low: -50.0, high: 50.0}   # Task 3: x and y forces, N
    stiffness_xy: {low: 500.0, high: 3000.0}    # Task 3: K_p,x and K_p,y, 1/s^2
  reward:                    # eqs. 8-12: -w L_delta(x) for the penalties, + w5 exp(-(F-mu)^2/2s^2)
    w_force: 0.01            # eq. 8, per N^2 of Huber loss of F_ref - F_z
    w_position: 1.0          # eq. 9, per m^2 (z_ref - z)
    w_force_rate: 2.0e-5     # eq. 10, per (N/s)^2 (dF_z/dt over one agent tick)
    w_velocity: 10.0         # eq. 11, per (m/s)^2 (z_dot)
    w_band: 1.0              # eq. 12, peak of the force-band Gaussian
    delta_force_n: 5.0
    delta_position_m: 0.01
    delta_force_rate_n_s: 50.0
    delta_velocity_m_s: 0.05
    band_mu_offset_n: 0.0    # band midpoint mu = F_ref + offset, N
    band_sigma_n: 6.0        # band width sigma, N
    divergence_penalty: 100.0
  observation:               # divisors of the observation blocks (see learning/observation.py)
    position_m: 0.1
    linear_velocity_m_s: 0.5
    angular_velocity_rad_s: 2.0
    force_n: 100.0
    torque_nm: 10.0
    clip: 10.0
    previous_action: applied   # z^-1 entry: the superposed command after the lag (applied) or the AI's own (ai)
  ppo:                       # stable-baselines3 PPO; n_steps = episode length (one update per episode)
    learning_rate: 0.0003
    batch_size: 50
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    log_std_init: -1.0       # initial exploration sd exp(-1) = 0.37 of the half-range; the verdict
                             # between the importance rules depends on it (docs/sweeps.md)
    net_arch: [64, 64]
    normalize_reward: false  # true: rewards scaled by the running sd of the return (SB3 VecNormalize)
  coadaptive:                # what PPO learns from a human-moved tick (ppo/algorithm/rules.py)
    importance: behaviour    # log-prob stored with the executed action: the sampled action's (behaviour),
                             # pi_old at the executed action (recomputed: every ratio starts at 1), or
                             # decoupled (Hilton et al. 2022: clip centred at 1, weight min(rho_bar, r0))
    rho_bar: 1.0             # decoupled: truncation of the behaviour weight (IMPALA's V-trace rho_bar = 1)
  ablations:                 # reference arms of `coadapt compare` / `simulate --arms`
    dapg_lambda0: 0.01       # DAPG demo weight lambda0 * lambda1^k (hand_dapg's dapg/examples/dapg.txt)
    dapg_lambda1: 0.95
    dapg_bc_epochs: 5        # DAPG's behaviour cloning before its updates (hand_dapg dapg.txt: bc_epochs,
    dapg_bc_batch_size: 32   # bc_batch_size, bc_learn_rate)
    dapg_bc_learning_rate: 0.001
  evaluation:
    success_threshold: 0.12  # success: test-episode force MAE <= 12 % of the mean reference force
    test_every_episode_until: 100   # autonomous runs test after every episode up to here,
    test_every_episodes: 5           # then after every 5th (and after the last)
    sustain_tests: 2                 # sustained success: 3 consecutive passing tests (k = 2; 0 = first pass)
  baseline:                  # PPO-only comparison
    episodes: {1: 600, 2: 700, 3: 400}
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]   # one per paired unit: P01..P10's sessions and arm runs train from seeds 0..9

human:
  feedback:
    # Eq. 13: intensity = (a*exp(-(e-mu)^2/(2 sigma_w^2)) + b*exp(-(e-mu)^2/(2 sigma_n^2))) / (a+b), in [0, 1].
    a: 0.75                  # weight of the wide Gaussian (dimensionless, >= 0; a + b > 0)
    b: 1.0                   # weight of the narrow Gaussian (dimensionless, >= 0)
    sigma_w: 12.0            # width of the wide Gaussian, N of force error (> 0)
    sigma_n: 6.0             # width of the narrow Gaussian, N of force error (> 0)
    mu: 0.0                  # force error of peak vibration, N
    dominance_window_s: 1.0  # eq. 14 running dominance on the display: window length, s
  device:
    force_max_n: 100.0       # full-scale press force (stick fully forward), N
    dualshock:
      vendor_id: 0x054c      # USB vendor id selecting the pad (Sony); a pad matches by vendor or name
      name_pattern: "PS4|DualShock|Wireless Controller|Sony"   # regex on the SDL joystick name
      index: null            # SDL device index to use instead of matching (int), or null
      resolve_from_mapping: true   # translate axis/buttons below through SDL's game-controller mapping
      # Indices below are SDL game-controller indices (= SDL HIDAPI PS4 driver and virtual pad order):
      # axes 0 LX, 1 LY, 2 RX, 3 RY, 4 L2, 5 R2; buttons 0 cross, 1 circle, 2 square, 3 triangle,
      # 4 share, 5 PS, 6 options, 7 L3, 8 R3, 9 L1, 10 R1, 11-14 d-pad, 15 touchpad.
      axis: 3                # press axis: right stick vertical
      dead_zone: 0.08        # stick deflection read as zero (fraction of full travel, 0..0.5)
      invert: true           # true: stick forward (SDL negative) presses harder; pulling back gives 0 N
      response_exponent: 1.0 # force = force_max_n * u**exponent; 1 linear, > 1 finer control near zero
      rumble_low_weight: 1.0   # low-frequency motor = weight * intensity (0..1)
      rumble_high_weight: 1.0  # high-frequency motor = weight * intensity (0..1)
      rumble_duration_ms: 100  # each rumble command lasts this long, refreshed every agent tick, ms
      buttons:
        confirm: 0           # cross: confirm / start the episode
        end_early: 3         # triangle: end the episode early
        pause: 6             # options: pause / resume
        back: 1              # circle: go back on a questionnaire page
      unplug_ramp_s: 0.5     # when the pad is unplugged the force ramps linearly to 0 N over this time, s
    keyboard:
      ramp_rate_n_per_s: 100.0   # force change while up/down is held, N/s
      keys:                  # pygame key names (pygame.key.key_code)
        up: up
        down: down
        confirm: return
        end_early: e
        pause: p
  display:                   # the participant's window
    width: 1280              # px
    height: 720              # px
    render_scale: 0.5        # the scene is rendered at this fraction of its panel and scaled up (speed)
    draw_every: 1            # draw every n-th agent tick (50 Hz / n frames per second)

study:
  consent:
    file: consent-v1.md
    version: "1"

  pre_questionnaire:
    id: pre
    title: Before the experiment
    instructions: >-
      A few questions about your prior experience. There are no right or wrong answers.
    items:
      - id: prior_joystick_use
        type: likert
        group: prior_experience
        text: How often have you used a joystick or game controller before today?
        anchors: &frequency [Never, Rarely, Sometimes, Often, Very often]
      - id: prior_video_games
        type: likert
        group: prior_experience
        text: How often do you play video games?
        anchors: *frequency
      - id: prior_robot_interaction
        type: likert
        group: prior_experience
        text: How often have you interacted with robots (at work, in a lab, or elsewhere)?
        anchors: *frequency
      - id: age_band
        type: choice
        group: demographics
        optional: true
        text: Your age (optional)
        options: ["18-24", "25-34", "35-44", "45-54", "55-64", "65 or older", "prefer not to say"]
      - id: gender
        type: choice
        group: demographics
        optional: true
        text: Your gender (optional)
        options: [female, male, non-binary, other, prefer not to say]

  post_questionnaire:
    id: post_task2
    title: After Task 2
    instructions: >-
      Please rate how much you agree with each statement about the tasks you just completed.
    items:
      # task difficulty and the interaction as a whole
      - id: task_difficulty
        type: likert
        group: difficulty
        text: The tasks were difficult to perform.
        anchors: &agree [Strongly disagree, Disagree, Neither agree nor disagree, Agree, Strongly agree]
      - id: sense_of_control
        type: likert
        group: interaction
        text: I had a clear sense of control over the force the robot applied.
        anchors: *agree
      - id: interaction_quality
        type: likert
        group: interaction
        text: The quality of my interaction with the robot was good.
        anchors: *agree
      # the vibrotactile feedback
      - id: vibration_intuitive
        type: likert
        group: feedback
        text: The vibrotactile (vibration) feedback was intuitive.
        anchors: *agree
      - id: vibration_helpful
        type: likert
        group: feedback
        text: The vibrotactile feedback helped me improve my performance.
        anchors: *agree
      - id: vibration_engaging
        type: likert
        group: feedback
        text: The vibrotactile feedback made the task more engaging.
        anchors: *agree
      # human adaptation
      - id: comfortable_over_time
        type: likert
        group: adaptation
        text: I felt more comfortable with the task over time.
        anchors: *agree
      - id: joystick_more_effective
        type: likert
        group: adaptation
        text: I learned to use the joystick more effectively.
        anchors: *agree
      - id: understood_robot_reactions
        type: likert
        group: adaptation
        text: I understood the robot's reactions better over time.
        anchors: *agree
      - id: adapted_to_vibration
        type: likert
        group: adaptation
        text: I adapted my behaviour based on the vibration feedback.
        anchors: *agree
      # sense of agency and trust
      - id: satisfied_robot_responses
        type: likert
        group: agency_trust
        text: I was satisfied with the robot's responses.
        anchors: *agree
      - id: collaboration_intuitive
        type: likert
        group: agency_trust
        text: The collaboration with the robot felt intuitive.
        anchors: *agree
      - id: input_contributed_success
        type: likert
        group: agency_trust
        text: My input contributed to the task's success.
        anchors: *agree
      - id: in_control_most_time
        type: likert
        group: agency_trust
        text: I felt in control most of the time.
        anchors: *agree
      - id: trusted_robot
        type: likert
        group: agency_trust
        text: I trusted the robot to do the task.
        anchors: *agree
      # open-ended comments
      - id: comments_task_structure
        type: free_text
        group: comments
        optional: true
        text: Any comments on the structure of the tasks?
      - id: comments_feedback_modalities
        type: free_text
        group: comments
        optional: true
        text: Any comments on the feedback (vibration and visual display)?
      - id: comments_improvements
        type: free_text
        group: comments
        optional: true
        text: What would you improve?

  training:
    explanation: >-
      You will help a simulated robot arm press a tool onto a table with a target force. The robot
      learns while you help. Use the right analog stick of the gamepad to add downward force
      (0 to 100 N); release it to add none. The screen shows the robot, a red sphere where the tool
      touches the table, your own input and a score of how much of the work the robot is doing. In
      the vibration condition the gamepad vibrates more strongly the closer the force is to the
      target. An episode is one trial of the task; press the triangle button when you think the
      robot can do the task alone.
    # force errors f_ref - f_meas demonstrated in turn, N: from far below to far above the target
    rumble_sweep_errors_n: [-40, -30, -20, -10, 0, 10, 20, 30, 40]
    sweep_step_s: 2.0

  blocks:
    - task: 1
      max_episodes: 10
      selected_only: false
    - task: 2
      max_episodes: 15
      selected_only: false
      questionnaire_after: post_task2
    - task: 3
      max_episodes: 20
      selected_only: true

  conditions:
    - id: vibrotactile_visual
      label: vibrotactile + visual
      vibrotactile: true
      cap: 5
    - id: visual
      label: visual only
      vibrotactile: false
      cap: 5

  assignment:
    method: counterbalanced
    seed: 0

  # how `coadapt simulate` picks the participants of selected_only blocks (Task 3): the best and the
  # worst performer of the Task-2 test episode, as in the paper
  selection:
    method: best_and_worst
    by_task: 2

  # autonomous fine-tuning of human-trained models (`coadapt retrain`; `coadapt simulate` runs these):
  # III.C continues the worst failed Task-2 model for 150 episodes; III.D fine-tunes the Task-3 models
  retrain:
    - {task: 2, episodes: 150, select: worst_failed}
    - {task: 3, episodes: 150, select: all}

  participant_id:
    pattern: "^P(0[1-9]|[1-9][0-9]{1,2})$"
  # The success criterion (test-episode force MAE <= 12 % of the reference) is
  # learning.evaluation.success_threshold: one number for baselines, sessions and analysis.

online:                      # the browser session (coadapt serve; docs/online.md)
  max_rtt_ms: 150            # largest round-trip time accepted; above it the episode pauses, ms (ITU-T G.114)
  ping_interval_ms: 500      # round-trip time and clock offset measured this often, ms
  max_message_bytes: 2048    # largest WebSocket message accepted from the browser, bytes
  max_messages_per_s: 250    # most messages per second from the browser (one input per 20 ms agent tick)
