"""Online wavelet-neural-network identifier (Morlet wavelets, IIR filter), baseline identifiers and the wnn_id node."""
