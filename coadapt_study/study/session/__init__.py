"""One session with a participant (`coadapt run`): its start-up checks, consent, the participant-facing
steps, resuming, the per-participant lock and the wall clock it keeps."""
