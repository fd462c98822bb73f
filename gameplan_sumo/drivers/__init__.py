"""The simulated humans: who drives (hidden valuations and the styles that follow), where
and when (demand), and how they react to a controller (comply or break form). This side
knows the ground truth; the controller never imports it."""
