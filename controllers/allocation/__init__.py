"""Optimal elevator/TVC allocation: pitch effectiveness read from the aircraft and the weighted least-squares allocator."""
