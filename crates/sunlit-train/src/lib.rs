//! Training HOG + linear SVM people detectors (offline; kept out of sunlit-hog so the detector stays lean).
