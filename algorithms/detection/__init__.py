"""Detectors: :mod:`.cfar` (CA/OS-CFAR on pulse-compressed radar range profiles, section 4.4),
:mod:`.ir_peaks` (sliding-window peaks of IR ranges and their SVM classifier, section 2.4) and
:mod:`.hog` (the HOG + linear SVM vehicle detector of section 4)."""
