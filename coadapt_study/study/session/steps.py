"""The participant-facing steps of a session (:class:`~coadapt_study.study.session.run.Session` mixes them
in): consent, questionnaires and the training, in the participant's window when there is one, else at the
experimenter's terminal or from the answers file.
"""

from __future__ import annotations

from contextlib import ExitStack
from typing import Any

from coadapt_study.display.pages import InfoPage
from coadapt_study.human.devices import HumanDevice
from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.study import ConditionConfig, Questionnaire, StudyConfig, TaskBlock
from coadapt_study.recording.readers import read_events, read_questionnaires
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.study.pages.flow import PageFlow, ScreenshotSink
from coadapt_study.study.pages.inputs import ScriptedResponder
from coadapt_study.study.pages.mirror import PageMirror
from coadapt_study.study.pages.texts import INSTRUCTIONS_MD, feedback_demo_md
from coadapt_study.study.questionnaire import answer_from_mapping, ask_questionnaire
from coadapt_study.study.session.checks import CONSENT_KEY, CONSENT_YES
from coadapt_study.study.session.consent import request_consent
from coadapt_study.study.terminal import Terminal

TRAINING_EVENT = "training_done"


class ParticipantSteps:
    """Consent, questionnaires and training, recorded as they are given."""

    #: The flow of the participant's pages (a browser session shows them through its own subclass).
    page_flow_class: type[PageFlow] = PageFlow

    opts: Any  # SessionOptions
    term: Terminal
    protocol: Protocol
    study: StudyConfig
    person: bool
    show_display: bool
    blocks: list[TaskBlock]
    answers: dict[str, dict[str, Any]] | None
    folder: Any
    _display: Any
    _flow: Any
    _shots: Any
    _save_training_state: Any  # resume.ResumedDevice

    def _ask_consent(self, device: HumanDevice, stack: ExitStack | None = None) -> bool:
        scripted: bool | None = None
        if self.answers is not None and CONSENT_KEY in self.answers:
            scripted = str(self.answers[CONSENT_KEY].get("given", "")).strip().lower() in CONSENT_YES
        elif device.answers_questionnaires:
            scripted = True
        flow = self._page_flow(device, stack)
        if flow is not None and (flow.responder is None) == (scripted is None):
            if flow.responder is not None:
                flow.responder.consent = bool(scripted)
            return flow.consent(self.study.consent)
        if self.answers is not None and CONSENT_KEY in self.answers:
            self.term.say(f"consent (version {self.study.consent.version}) from the answers file: {scripted}")
            return bool(scripted)
        if device.answers_questionnaires:
            self.term.say(f"consent (version {self.study.consent.version}): {device.name} consents")
            return True
        return request_consent(self.study.consent, self.term.ask, self.term.say)

    def _page_flow(self, device: HumanDevice, stack: ExitStack | None = None) -> Any:
        """The participant pages in the window (a person answers; a script answers with the same moves), or
        None without a window. Opens the window (with ``stack``) and the device on first use."""
        if self._flow is not None:
            return self._flow
        if not (self.show_display or self.opts.screenshot_dir):
            return None
        if self._display is None:
            if stack is None:
                return None
            self._make_display(stack)
        if not device.is_open:
            device.open()
            if stack is not None:
                stack.callback(device.close)

        self._flow = self.page_flow_class(
            self._display,
            device,
            mirror=PageMirror(self.term),
            screenshots=self._screenshots(),
            responder=None if self.person else ScriptedResponder(),
        )
        return self._flow

    def _screenshots(self) -> Any:
        if self._shots is None and self.opts.screenshot_dir is not None:
            self._shots = ScreenshotSink(self.opts.screenshot_dir)
        return self._shots

    def _questionnaire(self, rec: ParticipantRecorder, device: HumanDevice, q: Questionnaire) -> None:
        answered = rec.answered(q.id)
        if all(item.id in answered for item in q.items):
            return
        rec.event("questionnaire_started", questionnaire=q.id)
        script = None
        if self.answers is not None and q.id in self.answers:
            script = answer_from_mapping(q, self.answers[q.id], answered)
        elif device.answers_questionnaires:
            script = answer_from_mapping(q, device.answer(q), answered)
        flow = self._page_flow(device)
        if flow is not None and (flow.responder is None) == (script is None):
            if flow.responder is not None:
                flow.responder.answers[q.id] = dict(script or [])
            if "instructions" not in flow.visited:
                flow.info(InfoPage("instructions", "Instructions", INSTRUCTIONS_MD, button="Start"))

            def record(item: str, value: Any, revised: bool) -> None:
                rec.answer(q.id, item, value, revised=revised)
                if revised:
                    rec.event("answer_changed", questionnaire=q.id, item=item)

            flow.questionnaire(q, record, answered)
        elif script is not None:
            for item, value in script:
                rec.answer(q.id, item, value)
        else:
            ask_questionnaire(q, self.term.ask, self.term.say, lambda i, v: rec.answer(q.id, i, v), answered)
        rec.event("questionnaire_finished", questionnaire=q.id)

    def _questionnaires_done(self) -> bool:

        answers = read_questionnaires(self.folder)
        return all(self._answered_all(answers, q.id) for q in self._needed_questionnaires())

    def _training(self, rec: ParticipantRecorder, device: HumanDevice, condition: ConditionConfig) -> None:
        if any(e.get("event") == TRAINING_EVENT for e in read_events(rec.folder)):
            return

        tr = self.study.training
        flow = self._page_flow(device)
        if flow is not None:
            flow.info(InfoPage("training", "Training", tr.explanation.strip()))
        else:
            self.term.say(tr.explanation.strip())
        if condition.vibrotactile:
            self.term.say("Feedback demonstration: the pad vibrates as it will for these force errors (N):")
            shown: list[tuple[float, float]] = []
            for err in tr.rumble_sweep_errors_n:
                level = vibrotactile_intensity(err, self.protocol.human.feedback)
                device.send_feedback(level)
                shown.append((err, level))
                self.term.say(f"  error {err:+6.1f} N -> vibration {level:.2f}")
                if flow is not None:
                    flow.present(InfoPage("feedback_demo", "Feedback demonstration", feedback_demo_md(shown)))
                if self.person:
                    self.opts.pacing.sleep(tr.sweep_step_s)
            device.send_feedback(0.0)
            if flow is not None:
                flow.info(
                    InfoPage("feedback_demo", "Feedback demonstration", feedback_demo_md(shown, done=True))
                )
        self._save_training_state(rec, device)  # the device felt the demonstration (resume.py)
        rec.event(TRAINING_EVENT, vibrotactile_demo=condition.vibrotactile)
