"""The paper's scenario for outside learners: a batched NumPy API (batched.RoleSwitchBatch)
and PettingZoo environments over it (roleswitch_v0)."""
