# SB3 PPO on the primitive actions of this package's worlds (rl-zoo3 format). With options use
# smdp_ppo (SMDPPPO: masks and gamma**k advantages): see smdp_ppo.yml.
smile_sb3/FourRoom-v0: &fourroom
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  ent_coef: 0.01
  policy_kwargs:
    net_arch: [64, 64]

smile_sb3/FourRoom10x10-v0: *fourroom

smile_sb3/Playworld-v0:
  <<: *fourroom
  n_timesteps: !!float 3e5
  policy_kwargs:
    net_arch: [128, 128]
