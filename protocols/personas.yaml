# Synthetic participants: personas, cohort mix, per-participant jitter, questionnaire mapping.
# Validated by coadapt_study/protocol/synthetic.py (every field spelled out; no hidden defaults).
# Units: forces N, times s, rates N/s, rumble intensity 0..1 (eq. 13), Likert offsets in scale points.
#
# A synthetic participant perceives only what a participant perceives: the rumble (0 in the visual-only
# condition) and the display (contact marker, own input, running dominance). Within an episode it sweeps
# its press while it feels nothing (if it still expects a rumble) and hill-climbs on the felt rumble
# once it feels one, then tries letting go (handover); across episodes it starts from the input that made
# the rumble strongest, a little lower each episode once it perceived the target held at the end of the last
# (handover.fade_fraction), and eases off by the robot's
# estimated gain read from the dominance gauge. It ends a task early when the rumble stays strong while
# its own input is small (with rumble), or when the gauge has plateaued high (without any rumble felt).
# It sees the contact marker: with no contact and no rumble it presses harder (vision.push_rate_n_per_s)
# until the marker shows; having felt a rumble once (training), it searches when none is felt.
# In the paper's regime (protocols/coadaptation.yaml) the untrained policy makes no contact: the participant
# must add ~40 N to touch the surface and ~100 N to reach the band. In the easy regime
# (coadaptation-easy.yaml) it adds ~35 N to the untrained policy's 45 N.
# Nothing here is fitted to episode counts (tests/human/test_synthetic_regimes.py runs a family of regimes).

# Rationale of the parameters (values are chosen within these ranges per persona, never fitted to outcomes):
# - reaction_delay_s: simple reaction times to vibrotactile and visual onsets are ~0.15-0.25 s in young
#   adults (e.g. the classic ~0.2 s visual simple RT, Welford 1980; touch is a little faster).
# - perception.weber_fraction: vibrotactile intensity discrimination thresholds are ~1-2 dB, i.e. ~0.1-0.25
#   in relative amplitude (Craig 1972); the attentive persona's 0.08 is at the optimistic end.
# - perception.integration_s: temporal summation of vibrotactile intensity extends over ~0.5-1 s
#   (Verrillo 1965), hence the 0.5-0.6 s felt-intensity window.
# - motor.noise_sd_n / drift: isometric force variability is ~1-3 % of the produced force (Slifkin & Newell
#   1999), ~1-2 N at the 50-100 N a participant presses here.
# - motor.slew_limit_n_per_s, vision.push_rate_n_per_s: a thumb on an analog stick crosses its full travel
#   in ~0.3-0.5 s when moved ballistically (the slew limit), but visually guided ramps are several times
#   slower (the push rate: 0 -> 100 N in ~1.7-2.5 s).
# - handover / end_early: behavioural assumptions of ours (no published values), each stated beside it.

default: attentive

cohort_weights:            # relative frequency of each persona in a sampled cohort
  attentive: 0.3
  average: 0.5
  erratic: 0.2

jitter:                    # per participant, each float of these sections times exp(relative_sd * z)
  relative_sd: 0.15
  sections: [reaction_delay_s, motor, perception, search, vision, learning, handover]

questionnaire:             # what each Likert item's answer rests on (see AnswerSource in the schema)
  default_source: overall
  unknown_score: 0.5       # no basis (e.g. never felt any rumble): answer towards neutral
  sources:
    prior_joystick_use: joystick_experience
    prior_video_games: game_experience
    prior_robot_interaction: robot_experience
    task_difficulty: difficulty
    sense_of_control: control
    interaction_quality: overall
    vibration_intuitive: perceived_success
    vibration_helpful: rumble_guidance
    vibration_engaging: rumble_guidance
    comfortable_over_time: improvement
    joystick_more_effective: improvement
    understood_robot_reactions: trust
    adapted_to_vibration: rumble_guidance
    satisfied_robot_responses: trust
    collaboration_intuitive: overall
    input_contributed_success: contribution
    in_control_most_time: control
    trusted_robot: trust

personas:
  attentive:
    description: quick, precise and focused; uses the vibration well and remembers what worked
    reaction_delay_s: {low_s: 0.15, high_s: 0.20}
    motor:
      noise_sd_n: 0.8            # white noise on the press, sd per tick
      drift_sd_n: 0.8            # slow drift, stationary sd
      drift_tau_s: 2.0
      slew_limit_n_per_s: 250.0
    perception:
      rumble_threshold: 0.03     # weakest felt intensity (eq. 13 at |e| ~ 28 N)
      weber_fraction: 0.08       # smallest noticed relative change
      integration_s: 0.5         # felt intensity: mean over this window (the rumble flickers with PPO noise)
      flicker_fraction: 0.3      # a change must also exceed 0.3 x the flicker (sd in the window)
    search:
      sweep_rate_n_per_s: 30.0   # from the first guess (~25 N) the needed ~35 N within ~1 s
      climb_step_n: 8.0          # a step is judged after delay + settle + integration (~0.75 s)
      step_shrink: 0.6
      min_step_n: 1.0
      settle_s: 0.08
      converge_reversals: 1
      plateau_steps: 2
      plateau_feel: 0.8
      resume_drop: 2.0
    learning:
      memory_weight: 0.8
      prior_guess_mean_n: 25.0   # first guess of the needed press (~35 N in Task 1 with the untrained AI)
      prior_guess_sd_n: 8.0
      explore_sd_n: 5.0
      easing_gain: 1.0
      rumble_expectation: 1.0
      expectation_decay: 0.3
      search_min_expectation: 0.5
      judge_fraction: 0.5
      gauge_settle_s: 0.5
      steady_range_n: 6.0
      robot_gain_jnd: 0.03
    vision:                      # the red contact marker, seen through the same reaction delay
      # no marker and no rumble: the tool is off the surface, press harder until the marker shows.
      # A deliberate, visually guided ramp (0 -> 100 N in ~1.7 s), well below the ballistic slew limit
      # (250 N/s); visually guided isometric force ramps run at a few tenths of full scale per second
      # (e.g. Vaillancourt & Russell 2002; Slifkin & Newell 1999). Not fitted to any outcome.
      push_rate_n_per_s: 60.0
    handover: {from_episode: 2, fade_fraction: 0.15, hold_s: 0.5, release_rate_n_per_s: 30.0}
    end_early:                   # "the robot can do it alone"
      min_episodes: 4
      late_s: 0.8
      rumble_strong_fraction: 0.8
      rumble_strong_min: 0.25
      small_input_fraction: 0.15
      rumble_episodes: 2
      plateau_dominance: 0.97
      plateau_rise: 0.01
      plateau_episodes: 3
    answers:
      joystick_experience: 0.8
      game_experience: 0.7
      robot_experience: 0.4
      likert_bias: 0.2
      likert_noise_sd: 0.4
      skip_optional_prob: 0.1
      choices: {age_band: "25-34"}
      comments:
        comments_feedback_modalities: The vibration told me quickly when I was close to the target.
        comments_improvements: A clearer sign of when the robot takes over would help.
      default_comment: The tasks were clear and well paced.

  average:
    description: a typical participant; somewhat slower and noisier, moderate memory
    reaction_delay_s: {low_s: 0.18, high_s: 0.25}
    motor:
      noise_sd_n: 1.5
      drift_sd_n: 1.5
      drift_tau_s: 1.5
      slew_limit_n_per_s: 180.0
    perception:
      rumble_threshold: 0.05
      weber_fraction: 0.12
      integration_s: 0.6
      flicker_fraction: 0.4
    search:
      sweep_rate_n_per_s: 25.0
      climb_step_n: 8.0
      step_shrink: 0.65
      min_step_n: 1.5
      settle_s: 0.12
      converge_reversals: 1
      plateau_steps: 2
      plateau_feel: 0.8
      resume_drop: 2.0
    learning:
      memory_weight: 0.6
      prior_guess_mean_n: 20.0
      prior_guess_sd_n: 10.0
      explore_sd_n: 6.0
      easing_gain: 0.8
      rumble_expectation: 1.0
      expectation_decay: 0.4
      search_min_expectation: 0.5
      judge_fraction: 0.5
      gauge_settle_s: 0.6
      steady_range_n: 8.0
      robot_gain_jnd: 0.05
    vision:
      push_rate_n_per_s: 45.0    # slower than attentive, as its slew limit (180 vs 250 N/s)
    handover: {from_episode: 3, fade_fraction: 0.1, hold_s: 0.6, release_rate_n_per_s: 30.0}
    end_early:
      min_episodes: 5
      late_s: 0.8
      rumble_strong_fraction: 0.75
      rumble_strong_min: 0.25
      small_input_fraction: 0.2
      rumble_episodes: 2
      plateau_dominance: 0.96
      plateau_rise: 0.015
      plateau_episodes: 3
    answers:
      joystick_experience: 0.5
      game_experience: 0.5
      robot_experience: 0.2
      likert_bias: 0.0
      likert_noise_sd: 0.6
      skip_optional_prob: 0.25
      choices: {}
      comments: {}
      default_comment: It took a few tries to get a feel for how hard to push.

  erratic:
    description: slow, noisy and forgetful; feels only strong rumble and drifts a lot
    reaction_delay_s: {low_s: 0.25, high_s: 0.30}
    motor:
      noise_sd_n: 3.5
      drift_sd_n: 4.0
      drift_tau_s: 1.0
      slew_limit_n_per_s: 120.0
    perception:
      rumble_threshold: 0.10
      weber_fraction: 0.25
      integration_s: 0.7
      flicker_fraction: 0.5
    search:
      sweep_rate_n_per_s: 40.0
      climb_step_n: 8.0
      step_shrink: 0.75
      min_step_n: 3.0
      settle_s: 0.15
      converge_reversals: 1
      plateau_steps: 2
      plateau_feel: 0.8
      resume_drop: 1.5
    learning:
      memory_weight: 0.4
      prior_guess_mean_n: 30.0
      prior_guess_sd_n: 15.0
      explore_sd_n: 10.0
      easing_gain: 0.5
      rumble_expectation: 1.0
      expectation_decay: 0.5
      search_min_expectation: 0.4
      judge_fraction: 0.5
      gauge_settle_s: 0.8
      steady_range_n: 12.0
      robot_gain_jnd: 0.08
    vision:
      push_rate_n_per_s: 60.0    # hasty rather than slow; its noise and drift make it erratic
    handover: {from_episode: 2, fade_fraction: 0.2, hold_s: 0.4, release_rate_n_per_s: 40.0}
    end_early:
      min_episodes: 3
      late_s: 0.8
      rumble_strong_fraction: 0.6
      rumble_strong_min: 0.2
      small_input_fraction: 0.3
      rumble_episodes: 1
      plateau_dominance: 0.93
      plateau_rise: 0.03
      plateau_episodes: 2
    answers:
      joystick_experience: 0.3
      game_experience: 0.4
      robot_experience: 0.1
      likert_bias: -0.3
      likert_noise_sd: 0.9
      skip_optional_prob: 0.5
      choices: {}
      comments:
        comments_improvements: The stick was hard to hold steady.
      default_comment: I was not always sure what the robot was doing.
