"""The `arm` command (:mod:`.main`) and the pipeline's verbs, one module each."""
