"""Built-in plugin: uncertainty sets from linear models (files, or the pipeline's own)."""
