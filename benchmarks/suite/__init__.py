"""What the suite poses: built-in cases (paper, cable, spatial), user case files, and the paper's claims."""
