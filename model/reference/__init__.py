"""PyTorch twins of the UniHM networks in model/ (state-dict names = the C++ tensor names)."""
