"""The report: sections of tables and figures drawn from the run's own artifacts."""

__all__ = ["RESULTS"]

#: The results a report can take, by option name, and what each is.
RESULTS = {
    "hik": "T3.2, T3.3, T3.6 (marse eval-hik --out)",
    "swivel_loso": "T3.6 leave-one-subject-out, real or synthetic (marse eval-swivel --out)",
    "ch3": "T3.8, T3.9 (marse evaluate --out of the chapter-3 trials)",
    "ch3_explicit": "T3.8, T3.9 re-run with the explicit switching terms (marse evaluate --out)",
    "ch3_offset": "the regulation trials from an offset (marse evaluate --out)",
    "mpc": "the tuned MPC (marse tune-mpc)",
    "tube": "the tube set (marse build-tube)",
    "ch4": "T4.4, Fig. 4.10 (marse evaluate --out of the chapter-4 chain)",
    "ch4_explicit": "T4.4, Fig. 4.10 with the explicit switching terms (marse evaluate --out)",
    "emg": "T5.2 (marse train-emg --result)",
    "emg_real": "T5.2 on real recordings (marse eval-emg --result)",
    "emg_model": "the EMG classifiers with their confusion matrices (marse train-emg --out)",
    "ch5": "T5.4, T5.5 (marse evaluate --out of the mirror trials)",
    "faults": "a fault campaign's campaign.json (marse faults)",
    "sweep": "a sweep's table (marse sweep)",
    "identify": "the wearer identified against the true one (marse identify --summary)",
}
