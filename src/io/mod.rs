//! Mesh files in and out, and the analysis report.
