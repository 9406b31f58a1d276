"""Gesture recognition from one sample (paper section 4.1): noise augmentation,
cubic-spline resampling, PCA features, Gaussian-mixture HMMs and a DTW baseline."""
