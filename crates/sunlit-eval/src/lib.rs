//! Annotations, matching, detection and tracking metrics, reports and plots.
