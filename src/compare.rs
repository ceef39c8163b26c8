//! Image comparison (placeholder interface; the image helper replaces this file).
