"""The judge node: one executable for every level (paper Section III.A, Figure 3).

A thin wrapper around :class:`aj_judge.level.LevelJudge`: messages in, core calls, messages out.

Topics (relative; the runner remaps them per level, e.g.
``-r proposed:=tactician/proposed -r output:=cmd -r verdict:=tactician/verdict``):

* subscribes ``proposed`` (PrimitiveCommand at the tactician level, else OptionChoice) and
  ``step`` (aj_msgs/StepEvent);
* publishes ``verdict`` (aj_msgs/JudgeVerdict), then ``output`` (the proposal message with the
  judged action; same tick, episode, state_key).

Determinism: a proposal for (episode e, tick k) is decided only once every step event of
episode e up to tick k has been processed (step event k reports the transition into tick k);
earlier-arriving proposals wait in a FIFO. So DDS reordering between the two topics cannot change
a verdict, and the node decides exactly what the batch runner decides for the same seed.

Repeats: the lockstep env publishes a tick again when its command does not come (a message
lost before its reader matched: our subscriptions are volatile, aj_ros.node_qos). A repeated
step event changes nothing here; a repeated proposal of a tick already decided makes the judge
publish its verdict and output for it again, from a cache (no new draw), and one still waiting
is not queued twice. A restarted judge (``aj run --respawn``) receives no history and decides
from the first proposal it gets, with the probabilities it was built with.

Parameters: ``level``, ``preset`` (Table 3 row) and the explicit ``j0``, ``phi``, ``rho``,
``lower_bound``, ``upper_bound`` whose defaults come from that row, ``unsafe_after_backup``,
``seed``, ``unsafe``, ``backup``, ``backup_action``, ``tables`` (a saved probability table to
start from), ``freeze`` (read-only), and ``enabled`` (may be set at
run time, also through the std_srvs/SetBool service ``~/set_enabled``).
"""

from __future__ import annotations

from collections import deque, OrderedDict

from rclpy.node import Node
from rclpy.parameter import Parameter
from rcl_interfaces.msg import SetParametersResult
from std_srvs.srv import SetBool

from aj_judge.judge import JudgeConfig, UNSAFE_AFTER_BACKUP
from aj_judge.level import (BACKUPS, LEVEL_DEFAULTS, LEVELS, STATES, UNSAFE_EVENTS,
                            UNSAFE_SPEED_MAX, LevelJudge)
from aj_judge.presets import DEFAULT_ROW, ROWS, preset
from aj_msgs.msg import JudgeVerdict, OptionChoice, StepEvent
from aj_ros import node_main, node_qos as qos, record_msgs
from aj_ros.node_main import from_value_error, ParameterError, refused

#: Proposals held while their step events are outstanding; beyond this the oldest is dropped.
MAX_PENDING = 1000
#: Decisions whose messages are kept to be published again on a repeated proposal.
MAX_ANSWERED = 16
MAX_SEED = 2 ** 31 - 1


#: A bad parameter value; main() prints it in one line (aj_ros.node_main) and exits with code 2.
ConfigError = ParameterError


class JudgeNode(Node):
    """Judge of one hierarchy level, configured by parameters."""

    def __init__(self, **kwargs):
        super().__init__('judge', **kwargs)
        try:
            self._level_judge = self._configure()
        except (ValueError, TypeError) as exc:   # validate() and LevelJudge: 'name: reason'
            raise refused(self, from_value_error(exc)) from None
        self._level = self._level_judge.level
        self._msg_type = record_msgs.message_type(self._level)
        self._pending = deque()   # (message, proposal or None) in arrival order
        self._stepped = None      # (episode, tick) of the newest step event processed
        self.rejected = 0         # malformed or out-of-order proposals dropped
        self.decided = 0
        self.repeated = 0         # repeated proposals answered again from the cache
        self._answered = OrderedDict()   # proposal key -> the messages published for it
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._verdict_pub = qos.publisher(self, JudgeVerdict, 'verdict', qos.DECISION)
        self._output_pub = qos.publisher(self, self._msg_type, 'output', qos.DECISION)
        qos.subscription(self, StepEvent, 'step', self._on_step, qos.DECISION_SUB)
        qos.subscription(self, self._msg_type, 'proposed', self._on_proposal,
                         qos.DECISION_SUB)
        self.create_service(SetBool, '~/set_enabled', self._on_set_enabled)
        cfg = self._level_judge.judge.config
        self.get_logger().info(
            f'judge for level {self._level}: j0={cfg.j0} phi={cfg.phi} rho={cfg.rho} '
            f'bounds=[{cfg.lower_bound}, {cfg.upper_bound}] unsafe={self._level_judge.unsafe} '
            f'backup={self._level_judge.backup}'
            + (f' ({self._level_judge.backup_action})'
               if self._level_judge.backup_action is not None else '')
            + f' seed={self._seed} enabled={self._level_judge.enabled}')
        if self._tables:
            self.get_logger().info(
                f'judge for level {self._level}: loaded tables {self._tables} '
                f'({self._level_judge.judge.state_count} states), freeze {self._freeze}')

    # -- parameters ---------------------------------------------------------------------------
    def _declare(self, name, default, description, limits=None, read_only=True):
        """One parameter (node_main.declare): ``limits`` (low, high) for a number, the
        allowed strings for a str; ParameterError in one line on a wrong type, range or
        choice."""
        return node_main.declare(self, name, default, description, limits, read_only)

    def _configure(self) -> LevelJudge:
        level = self._declare('level', 'tactician', 'hierarchy level the judge sits at',
                              limits=LEVELS)
        row = self._declare('preset', DEFAULT_ROW,
                            'Table 3 row giving the defaults of j0, phi, rho, lower_bound',
                            limits=(ROWS[0], ROWS[-1]))
        base = preset(row)
        values = {
            'j0': self._declare('j0', base.j0, 'initial overrule probability of an unseen state '
                                '(Algorithm 1, line 6) [-]; default from preset',
                                limits=(0.0, 1.0)),
            'phi': self._declare('phi', base.phi, 'forgiveness factor, 0 < phi < 1 (Eq. 4) [-]; '
                                 'default from preset',
                                 limits=(0.0, 1.0)),
            'rho': self._declare('rho', base.rho, 'punishment factor, rho > 1 (Eq. 4) [-]; '
                                 'default from preset',
                                 limits=(1.0, 1000.0)),
            'lower_bound': self._declare('lower_bound', base.lower_bound,
                                         'lower bound of every overrule probability [-]',
                                         limits=(0.0, 1.0)),
            'upper_bound': self._declare('upper_bound', base.upper_bound,
                                         'upper bound of every overrule probability [-]',
                                         limits=(0.0, 1.0)),
            'unsafe_after_backup': self._declare(
                'unsafe_after_backup', base.unsafe_after_backup,
                'unsafe transition after the backup action was executed: punish (paper) or hold',
                limits=UNSAFE_AFTER_BACKUP),
        }
        config = JudgeConfig(**values).validate()
        self._seed = self._declare('seed', 0, 'run seed; the generator is '
                                   'component_rng(seed, "judge/<level>")',
                                   limits=(0, MAX_SEED))
        defaults = LEVEL_DEFAULTS[level]
        unsafe = self._declare('unsafe', defaults['unsafe'],
                               'step event flag that makes a transition unsafe',
                               limits=UNSAFE_EVENTS)
        unsafe_speed = self._declare('unsafe_speed', defaults['unsafe_speed'],
                                     'with unsafe collision: a bounce counts as unsafe only from '
                                     'this impact speed on; 0: every bounce [m/s]',
                                     limits=(0.0, UNSAFE_SPEED_MAX))
        backup = self._declare('backup', defaults['backup'], 'how the backup action is chosen',
                               limits=BACKUPS)
        state = self._declare('state', defaults['state'], 'what the judge keys its probabilities on: the '
                              'proposal state key (full) or, at the tactician, a coarser part',
                              limits=STATES)
        default_action = defaults['backup_action']
        backup_action = self._declare(
            'backup_action', -1 if default_action is None else default_action,
            'constant backup action or option (backup constant); -1: none / level default',
            limits=(-1, 255))
        enabled = self._declare('enabled', True, 'false: pass proposals through unjudged and '
                                'freeze the probabilities; may be set at run time',
                                read_only=False)
        self._tables = self._declare('tables', '', 'probability table file to start from '
                                     '(judge_<level>.json of `aj experiment --save-tables`); '
                                     'empty: no state known')
        self._freeze = self._declare('freeze', False, 'no Eq. 4 updates and no new states: the '
                                     'table stays as loaded')
        level_judge = LevelJudge.for_level(
            level, config, self._seed, unsafe=unsafe, unsafe_speed=unsafe_speed, backup=backup,
            backup_action=None if backup_action < 0 else backup_action, state=state,
            enabled=enabled,
            frozen=self._freeze)
        if self._tables:
            try:
                level_judge.load(self._tables)  # the core's own check and load
            except ValueError as exc:
                raise ParameterError('tables', str(exc)) from None
        return level_judge

    def _validate_parameters(self, parameters) -> SetParametersResult:
        for param in parameters:
            if param.name == 'enabled' and param.type_ != Parameter.Type.BOOL:
                return SetParametersResult(successful=False,
                                           reason='enabled: must be a bool')
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters) -> None:
        for param in parameters:
            if param.name == 'enabled' and bool(param.value) != self._level_judge.enabled:
                self._level_judge.set_enabled(bool(param.value))
                self.get_logger().info(f'judge {"enabled" if param.value else "disabled"} '
                                       f'(after {self.decided} decisions)')

    def _on_set_enabled(self, request, response):
        result = self.set_parameters([Parameter('enabled', Parameter.Type.BOOL,
                                                bool(request.data))])[0]
        response.success = bool(result.successful)
        response.message = ('enabled' if request.data else 'disabled') if result.successful \
            else result.reason
        return response

    # -- topics -------------------------------------------------------------------------------
    def _ready(self, proposal) -> bool:
        """Whether every step event up to the proposal's tick has been processed."""
        return self._stepped is not None and \
            self._stepped >= (proposal.episode, proposal.tick)

    def _on_step(self, msg: StepEvent) -> None:
        key = (int(msg.episode), int(msg.tick))
        if self._stepped is not None and key <= self._stepped:
            return   # a repeated tick: its unsafe flags and episode end are counted once
        self._level_judge.on_step(msg)  # StepEvent has the StepInfo fields the core reads
        self._stepped = key
        self._release()

    @staticmethod
    def _key(msg) -> tuple:
        terminated = isinstance(msg, OptionChoice) and bool(msg.terminated)
        return int(msg.episode), int(msg.tick), terminated

    def _on_proposal(self, msg) -> None:
        key = self._key(msg)
        answered = self._answered.get(key)
        if answered is not None:   # a repeat: say again what was said, no new decision
            self.repeated += 1
            for publisher, out in answered:
                publisher.publish(out)
            return
        if any(self._key(waiting) == key for waiting, _ in self._pending):
            return
        if key[2]:
            self._pending.append((msg, None))  # not a choice: forwarded as is, in order
        else:
            self._pending.append((msg, record_msgs.proposal_from_msg(msg)))
        if len(self._pending) > MAX_PENDING:
            dropped, _ = self._pending.popleft()
            self.rejected += 1
            self.get_logger().warning(
                f'more than {MAX_PENDING} proposals wait for step events; dropped the one for '
                f'episode {dropped.episode} tick {dropped.tick} [{self.rejected} rejected]')
        self._release()

    def _publish(self, key, messages) -> None:
        """Publish a decision's messages and keep them for a repeated proposal."""
        for publisher, out in messages:
            publisher.publish(out)
        self._answered[key] = messages
        while len(self._answered) > MAX_ANSWERED:
            self._answered.popitem(last=False)

    def _release(self) -> None:
        while self._pending:
            msg, proposal = self._pending[0]
            probe = proposal or record_msgs.proposal_from_option(msg)
            if not self._ready(probe):
                return
            self._pending.popleft()
            if proposal is None:
                self._publish(self._key(msg), [(self._output_pub, msg)])
            else:
                self._decide(msg, proposal)

    def _decide(self, msg, proposal) -> None:
        try:
            verdict = self._level_judge.decide(proposal)
        except ValueError as exc:
            self.rejected += 1
            self.get_logger().warning(
                f'rejected proposal for episode {proposal.episode} tick {proposal.tick}: {exc} '
                f'[{self.rejected} rejected]')
            return
        self.decided += 1
        # Verdict first: the actor holds it before the env steps on with the output.
        self._publish(self._key(msg), [
            (self._verdict_pub, record_msgs.verdict_to_msg(verdict, stamp=msg.header.stamp)),
            (self._output_pub, record_msgs.judged_output(msg, verdict))])


def main(args=None):
    # The single-threaded executor: this rclpy's EventsExecutor crashes at once on the node's
    # SetBool service ("SystemError: null argument to internal routine"; fixed in rclpy 7.1.11).
    node_main.run(JudgeNode, args, name='judge', executor='single')


if __name__ == '__main__':
    main()
