"""The Rough Mimetic Neural Controller (section 3.2): rough network, Levenberg–Marquardt training, online mimetic learner, controller."""
