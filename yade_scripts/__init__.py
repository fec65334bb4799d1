"""Runnable scenes (one per file: /usr/bin/python3 yade_scripts/NAME.py key=value ...) and, in
studies/, the project's studies (/usr/bin/python3 -m yade_scripts.studies.NAME key=value ...)."""
