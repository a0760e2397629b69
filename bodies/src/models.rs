//! Runtime trait impls for the generated models.
