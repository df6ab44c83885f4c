"""Chapter 5's wrist orientation estimator: EMG window classification and the admittance filter."""
