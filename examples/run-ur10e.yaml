# metrobot run: calibrate a simulated UR10e with 90 configurations (the reference setup's budget).
seed: 7
calibration:
  robot: ur10e
  candidates: 600
  select: 90
  validation: 60
  budgets: [15, 30, 45, 60, 90]
  tracker_noise_m: 0.0002      # 0.2 mm per axis
  occlusion_probability: 0.05  # some markers hidden by the arm
characterize:
  enabled: false               # the shipped turntable cell is the Panda's
acoustics:
  enabled: true                # the microphone campaign around a source on a stand instead
