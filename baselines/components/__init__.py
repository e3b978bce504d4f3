"""Named pieces the baselines are composed of: reward sources, sharing rules, a representation.

A data-sharing method is "CQL + a reward source + a sharing rule": the reward source says what
reward a (possibly relabeled) transition gets for the task it is trained for (`rewards`), the
sharing rule says how much of other tasks' data each task sees and with what weight
(`sharing`). ACL adds a pretrained, frozen state representation the learner reads through its
encoder slot (`representation`); encoders and the MLP builder are in `encoders` and `networks`.
"""
