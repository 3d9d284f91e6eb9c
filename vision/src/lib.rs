//! Light-field vision and its Back words (filled in by the vision issue).
