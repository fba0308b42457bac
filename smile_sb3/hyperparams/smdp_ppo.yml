# SMDPPPO (smile_sb3.smdp_ppo.SMDPPPO) over primitives + SMILe options (rl-zoo3 format; the algo
# is registered as smdp_ppo by smile_sb3.zoo). Masks come from OptionsWrapper.action_masks();
# advantages and returns bootstrap with gamma**k per decision (k = info["option_steps"]), lambda
# per decision (gae_lambda_per: decision). The same untuned values as ppo.yml / ppo_mask.yml and
# smile-sb3 train --algo ppo; gamma must equal the wrapper's.
smile_sb3/FourRoom-v0: &fourroom
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  env_wrapper:
    - smile_sb3.zoo.options_wrapper:
        gamma: 0.95
  learning_rate: !!float 3e-4
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  ent_coef: 0.01
  gae_lambda_per: 'decision'
  policy_kwargs:
    net_arch: [64, 64]

smile_sb3/FourRoom10x10-v0: *fourroom

smile_sb3/Playworld-v0:
  <<: *fourroom
  n_timesteps: !!float 3e5
  policy_kwargs:
    net_arch: [128, 128]
