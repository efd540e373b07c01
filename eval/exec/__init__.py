"""Where jobs run: this process, a pool of processes, or Ray (:mod:`.ray_exec`)."""
