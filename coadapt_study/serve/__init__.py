"""The web front end (``coadapt serve``): a study session in the participant's own browser.

- :mod:`.tokens`: participant links (``secrets``, 256 bits, stored only as SHA-256) and the admin token;
- :mod:`.messages`: the WebSocket message schema (pydantic), both directions;
- :mod:`.app`: the Starlette application: routes, Origin check, message bounds; it only relays;
- :mod:`.hub`: the live sessions: one browser per token, one worker process per session;
- :mod:`.worker`: the session worker: :class:`~coadapt_study.study.session.run.Session` with a
  :class:`~coadapt_study.human.devices.web.WebDevice`, a :class:`.display.WebDisplay` and web pages;
- :mod:`.client`: a participant over the wire (the synthetic participant seeing only what a browser sees).
"""
