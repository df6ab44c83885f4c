"""The thesis's own figures for the trials of chapters 3–5 (T3.8, T3.9, T4.4, T5.4, T5.5), printed
beside ours, read from the controllers' catalogue entries (:mod:`marsecli.control.
thesis_controllers` says what each table holds).
"""

from marsecli.control import catalogue

#: T3.8: without a subject, per controller and motion (mean RMS, 1e-4 rad).
T3_8 = catalogue.published("T3.8")
#: T3.9: with subjects 1–3, per controller, motion and subject (mean RMS, 1e-4 rad).
T3_9 = catalogue.published("T3.9")
#: The ranking both tables show, best first.
RANKING = catalogue.ranked("T3.8")
#: T4.4: per controller, RMS per joint, their mean, the normalised mean and the step time.
T4_4 = catalogue.published("T4.4")
#: T4.4's ranking, best first; Fig. 4.10 (RMS per trial) is published as a figure only.
RANKING_CH4 = catalogue.ranked("T4.4")
#: T5.4 and T5.5: chapter 5's proposed controller on the mirror sequence, per joint.
T5_4 = catalogue.published("T5.4")[catalogue.proposed(5)]
T5_5 = catalogue.published("T5.5")[catalogue.proposed(5)]
