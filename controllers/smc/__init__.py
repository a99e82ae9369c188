"""The sliding-mode controller (section 3.3, Eq. 15–19)."""
