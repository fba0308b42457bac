# SMDPDQN (smile_sb3.smdp_dqn.SMDPDQN) hyperparameters in rl-zoo3's format, read by
#   python -m smile_sb3.zoo train --algo smdp_dqn --env smile_sb3/FourRoom-v0 [--options FILE]
# (smile_sb3.zoo passes this file as --conf-file). Not tuned: SB3's DQN defaults scaled down to
# small worlds, and SMILe's gamma 0.95, which must equal the OptionsWrapper's gamma.
# The env_wrapper adds the options of --options FILE (or of $SMILE_SB3_OPTIONS; none: primitives).
# SMDPDQN's option-learning keys are accepted here and with --hyperparams, e.g.
#   --hyperparams interrupt:True intra_option:True
# (interrupt: the Q-network stops options where another action is worth more; intra_option: the
# primitive steps inside options also enter the replay buffer). Unset, SMDPDQN's defaults apply
# (both on when --options gives at least one option, off without options).
smile_sb3/FourRoom-v0: &fourroom
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  env_wrapper:
    - smile_sb3.zoo.options_wrapper:
        gamma: 0.95
  learning_rate: !!float 1e-3
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 64
  gamma: 0.95
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 500
  exploration_fraction: 0.2
  exploration_final_eps: 0.05
  policy_kwargs:
    net_arch: [64, 64]

smile_sb3/FourRoom10x10-v0: *fourroom

smile_sb3/Playworld-v0:
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  env_wrapper:
    - smile_sb3.zoo.options_wrapper:
        gamma: 0.95
  learning_rate: !!float 5e-4
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 128
  gamma: 0.95
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 1000
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
  policy_kwargs:
    net_arch: [128, 128]
