"""The learned disturbance of chapter 4: data from trials, the GP model, its training."""
