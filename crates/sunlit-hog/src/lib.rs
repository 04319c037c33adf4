//! OpenCV-compatible HOG descriptor, linear SVM models, multi-scale detection, grouping and training.
