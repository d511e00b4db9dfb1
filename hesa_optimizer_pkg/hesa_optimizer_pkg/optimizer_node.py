"""
The optimizer node: Hi-PSO, conventional PSO and k-fold swarm learning behind ROS interfaces.

A thin adapter over :mod:`hesa_optimizer_pkg.core` (through :mod:`hesa_optimizer_pkg.jobs`):

* services ``~/optimize`` (hesa_msgs/srv/Optimize) and ``~/kfold`` (hesa_msgs/srv/KFold): the
  caller waits for the result, the node does not (each job runs in its own executor thread;
  services, actions and other requests are answered meanwhile);
* actions ``~/optimize_action`` (hesa_msgs/action/Optimize) and ``~/kfold_action``
  (hesa_msgs/action/KFold): the same jobs with progress feedback and cancel;
* topic ``~/progress`` (hesa_msgs/msg/Progress): every iteration of every running job.

The twin is called in-process (the core's batched evaluation, tens of thousands of designs a
second) with the model constants of the running twin node: each job starts by reading
``/hesa/twin``'s parameters (GetParameters over DDS), so a ``hesa param set twin ...`` or a
calibration loaded with ``--params-file`` is what the next job optimizes. Without a twin node
the job uses ``twin_parameters_file`` (or the packaged defaults) and says so in its message;
every result records the fingerprint of the constants it used.

Goals that will be refused (a malformed goal, a job over its limits, all job slots taken) are
rejected at goal time; the reason goes out on ``~/goal_rejections`` (std_msgs/String, JSON
with the goal's digest) so that the client can print it.
"""

import hashlib
import json
import math
from pathlib import Path
import threading
import time
import uuid

from hesa_msgs.action import KFold as KFoldAction, Optimize as OptimizeAction
from hesa_msgs.msg import KFoldResult, OptimizationResult, Progress
from hesa_msgs.srv import KFold, Optimize
from hesa_twin_pkg.conversions import design_from_msg, design_to_msg, duty_cycle_from_msg, \
    evaluation_from_metrics, RequestError as MessageError
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import DESIGN_FIELDS
from hesa_twin_pkg.core.parameters import load_parameters, ParameterError
from hesa_twin_pkg.core.paths import data_dir
from hesa_twin_pkg.limits import DEFAULT_MAX_GRID_STEPS, grid_limit_error
from hesa_twin_pkg.node_common import message_digest, run_node, StartRefused
from hesa_twin_pkg.topics import EVENTS_QOS
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
from rcl_interfaces.srv import GetParameters
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from std_msgs.msg import String

from .core.errors import Cancelled, RequestError
from .core.pso import resolve_config, swarm_config_digest
from .jobs import check_budget, check_run_name, make_evaluator, planned_iterations, \
    ProgressTracker, resolve_method, resolve_objective, run_kfold, run_optimize, swarm_overrides

#: Design fields a goal may fix (the four the study does not optimize).
FIXABLE_FIELDS = ('internal_resistance_ohm', 'external_resistance_ohm',
                  'hpa_precharge_pressure_pa', 'hpa_volume_m3')


def default_pool_dir():
    """Where memory pools go unless the parameter says otherwise."""
    return str(data_dir('memory_pools'))


#: Default of ``max_job_evaluations``: twin evaluations one job may plan (all k-fold groups
#: together); about a minute of twin time on the study cycles.
DEFAULT_MAX_JOB_EVALUATIONS = 2_000_000
#: After this long [s] the twin node is discovered if it runs (a job then never waits for it).
DISCOVERY_GRACE_S = 5.0
#: Progress (topic and action feedback) is sent at most this often per job [s].
PROGRESS_INTERVAL_S = 0.1


class Busy(RuntimeError):
    """All job slots are taken."""


class OptimizerNode(Node):
    """Runs optimizer jobs for services and actions, never blocking the node."""

    def __init__(self, **kwargs):
        super().__init__('optimizer', **kwargs)
        self._started = time.monotonic()
        self._declare_parameters()
        path = self.get_parameter('twin_parameters_file').value
        try:
            self._file_params = load_parameters(path or None)
        except (OSError, ParameterError) as err:
            raise StartRefused('twin_parameters_file: %s' % err) from err
        self._file_source = 'file %s' % path if path else 'the packaged defaults'
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._store_parameters)
        self._slots_lock = threading.Lock()
        self._running = 0
        self._stopping = threading.Event()
        group = ReentrantCallbackGroup()
        self._group = group
        self._twin_client = None
        self._progress = self.create_publisher(Progress, '~/progress', EVENTS_QOS)
        self._rejections = self.create_publisher(String, '~/goal_rejections', EVENTS_QOS)
        self.create_service(Optimize, '~/optimize', self._optimize_service, callback_group=group)
        self.create_service(KFold, '~/kfold', self._kfold_service, callback_group=group)
        self._actions = [
            ActionServer(self, OptimizeAction, '~/optimize_action', self._optimize_action,
                         goal_callback=lambda g: self._accept_goal('optimize', g),
                         cancel_callback=self._accept_cancel, callback_group=group),
            ActionServer(self, KFoldAction, '~/kfold_action', self._kfold_action,
                         goal_callback=lambda g: self._accept_goal('kfold', g),
                         cancel_callback=self._accept_cancel, callback_group=group),
        ]
        self.get_logger().info('optimizer ready: memory pools in %s'
                               % self.get_parameter('memory_pool_dir').value)

    def _declare_parameters(self):
        self.declare_parameter('max_concurrent_jobs', 2, ParameterDescriptor(
            description='jobs (services and actions together) allowed to run at once; '
                        'more are refused with BUSY',
            integer_range=[IntegerRange(from_value=1, to_value=16, step=1)]))
        self.declare_parameter('memory_pool_dir', default_pool_dir(), ParameterDescriptor(
            description='folder of the k-fold memory pools (one JSON file per run)'))
        self.declare_parameter('twin_parameters_file', '', ParameterDescriptor(
            description='YAML of twin model constants (twin_defaults.yaml format) used when '
                        'the twin node does not answer; empty = the packaged defaults',
            read_only=True))
        self.declare_parameter('twin_node', '/hesa/twin', ParameterDescriptor(
            description='twin node whose parameters every job reads at its start (empty = '
                        'always use twin_parameters_file)'))
        self.declare_parameter('twin_parameters_timeout_s', 2.0, ParameterDescriptor(
            description="wait for the twin node's parameters at a job start [s]; after it, "
                        'the job uses twin_parameters_file and says so',
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=60.0)]))
        self.declare_parameter('max_grid_steps', DEFAULT_MAX_GRID_STEPS, ParameterDescriptor(
            description='most RK4 steps per period (finest grid) a duty cycle of a job may '
                        'need; more is refused as INVALID_REQUEST before the job starts',
            integer_range=[IntegerRange(from_value=1000, to_value=100_000_000, step=1)]))
        self.declare_parameter('max_job_evaluations', DEFAULT_MAX_JOB_EVALUATIONS, (
            ParameterDescriptor(
                description='most twin evaluations a job may plan (particles x (iterations + '
                            '1), or the budget, times the k-fold groups); more is refused as '
                            'INVALID_REQUEST before the job starts',
                integer_range=[IntegerRange(from_value=1000, to_value=1_000_000_000,
                                            step=1)])))

    def on_stop_requested(self):
        """Refuse new jobs and cancel the running ones: the process is stopping (run_node)."""
        self._stopping.set()

    def busy(self):
        """Return True while a job runs (a stop waits for its CANCELLED answer: run_node)."""
        with self._slots_lock:
            return self._running > 0

    def destroy_node(self):
        for server in self._actions:
            server.destroy()
        return super().destroy_node()

    def _validate_parameters(self, parameters):
        for p in parameters:
            if p.name == 'memory_pool_dir' and not str(p.value).strip():
                return SetParametersResult(successful=False,
                                           reason='memory_pool_dir must not be empty')
        return SetParametersResult(successful=True)

    def _store_parameters(self, parameters):
        if any(p.name == 'twin_node' for p in parameters):
            self._twin_client = None  # made again for the new name at the next job

    # -- twin parameters -----------------------------------------------------------------------
    def _twin_parameters(self):
        """
        Return (TwinParameters, where from) for a job: the twin node's current ones.

        Falls back to ``twin_parameters_file`` (or the packaged defaults) when no twin node
        serves its parameters within ``twin_parameters_timeout_s``; a value the twin does not
        have keeps the file's.
        """
        twin = self.get_parameter('twin_node').value.rstrip('/')
        if not twin:
            return self._file_params, self._file_source
        client = self._twin_client
        if client is None:
            client = self._twin_client = self.create_client(
                GetParameters, twin + '/get_parameters', callback_group=self._group)
        timeout = self.get_parameter('twin_parameters_timeout_s').value
        fallback = '%s (no twin node %s answered)' % (self._file_source, twin)
        # discovery on one host takes well under a second: a twin not seen once the node has
        # run a few seconds is not running, and a job does not wait for it
        wait = min(timeout, max(0.0, self._started + DISCOVERY_GRACE_S - time.monotonic()))
        if not client.service_is_ready() and not client.wait_for_service(timeout_sec=wait):
            return self._file_params, fallback
        names = list(self._file_params.as_dict())
        done = threading.Event()
        future = client.call_async(GetParameters.Request(names=names))
        future.add_done_callback(lambda f: done.set())
        if not done.wait(timeout) or future.result() is None:
            client.remove_pending_request(future)
            return self._file_params, fallback
        values = {}
        for name, value in zip(names, future.result().values):
            if value.type:  # NOT_SET (0): the twin has no such parameter
                v = parameter_value_to_python(value)
                values[name] = tuple(v) if isinstance(v, list) else v
        return self._file_params.replace(**values), 'twin node %s' % twin

    # -- job slots ---------------------------------------------------------------------------
    def _take_slot(self):
        with self._slots_lock:
            if self._stopping.is_set():
                raise Busy('the optimizer node is shutting down; retry on a running one')
            limit = self.get_parameter('max_concurrent_jobs').value
            if self._running >= limit:
                raise Busy('%d jobs are running (max_concurrent_jobs); retry later' % limit)
            self._running += 1

    def _release_slot(self):
        with self._slots_lock:
            self._running -= 1

    # -- request parsing ---------------------------------------------------------------------
    def _check_goal(self, kind, goal, params):
        """
        Refuse (RequestError / MessageError) a goal that is malformed or over the limits.

        Cheap: it runs in the action goal callback, so that such goals are rejected at goal
        time, and again at the start of every job.
        """
        if goal.seed < 0:
            raise RequestError('seed must be >= 0, got %d' % goal.seed)
        if kind == 'optimize':
            method, _, variant = resolve_method(goal.method)
            cycles = [duty_cycle_from_msg(goal.duty_cycle)[1]]
            self._fixed_fields(goal.fixed, params)
        else:
            method, _, variant = resolve_method(goal.method, allow_pso=False)
            cycles = list(self._kfold_cycles(list(goal.cycles)).values())
            check_run_name(goal.run_name or 'derived')
        overrides = swarm_overrides(goal.particles, goal.iterations)
        budget = check_budget(goal.budget)
        limit = self.get_parameter('max_grid_steps').value
        for cycle in cycles:
            reason = grid_limit_error(params, cycle, limit)
            if reason:
                raise RequestError(reason)
        config = resolve_config(variant, None, **overrides)
        iterations = planned_iterations(variant, overrides) if budget is None else \
            (goal.iterations or math.inf)
        per_run = min(budget or math.inf, config.n_particles * (iterations + 1))
        total = per_run * len(cycles)
        cap = self.get_parameter('max_job_evaluations').value
        if total > cap:
            raise RequestError(
                '%s %s would plan %s twin evaluations (particles x (iterations + 1) or the '
                'budget, x %d cycle(s)), above max_job_evaluations = %d: lower particles, '
                'iterations or budget, or raise the node parameter'
                % (kind, method, 'unbounded' if math.isinf(total) else '%d' % total,
                   len(cycles), cap))

    def _fixed_fields(self, design_msg, params):
        """Return the overrides of the non-optimized fields in a Design (0 = default)."""
        for name in DESIGN_FIELDS:
            if name not in FIXABLE_FIELDS and getattr(design_msg, name) != 0.0:
                raise RequestError('fixed.%s: only %s can be fixed, the other four are what '
                                   'the optimizer chooses' % (name, ', '.join(FIXABLE_FIELDS)))
        row = design_from_msg(design_msg, params)
        return {name: float(row[DESIGN_FIELDS.index(name)]) for name in FIXABLE_FIELDS
                if getattr(design_msg, name) != 0.0}

    def _kfold_cycles(self, names):
        names = list(names) or list(STUDY_DUTY_CYCLES)  # names are strict, as everywhere
        unknown = [n for n in names if n not in STUDY_DUTY_CYCLES]
        if unknown:
            raise RequestError('cycles %s are not study cycles (%s)'
                               % (unknown, ', '.join(STUDY_DUTY_CYCLES)))
        if len(set(names)) != len(names):
            raise RequestError('cycles %s: each cycle at most once' % names)
        if len(names) < 2:
            raise RequestError('k-fold needs at least two cycles (one to learn, one to test)')
        return {n: STUDY_DUTY_CYCLES[n] for n in names}

    def _pool_path(self, goal, method, variant, cycles, evaluator, params):
        # derived names carry the fingerprints of the twin's code and of the swarm
        # configuration, and the parameters': after a model change, a redefined variant or a
        # parameter change the same goal starts a new pool instead of resuming an old one
        objective = '' if goal.objective in ('', 'eta_r') else '_' + goal.objective
        code = hashlib.sha256((evaluator.code_fingerprint() + swarm_config_digest(
            variant, swarm_overrides(goal.particles, goal.iterations))).encode()).hexdigest()
        name = goal.run_name or 'kfold_%s%s_%s_p%d_n%d_b%d_s%d_%s_%s' % (
            method, objective, '-'.join(cycles), goal.particles, goal.iterations, goal.budget,
            goal.seed, code[:8], params.fingerprint()[:8])
        folder = Path(self.get_parameter('memory_pool_dir').value).expanduser()
        folder.mkdir(parents=True, exist_ok=True)
        return folder / (check_run_name(name) + '.json')

    # -- progress ----------------------------------------------------------------------------
    def _reporter(self, job_id, job, feedback=None):
        """
        Return the progress callback of a job, sending at most one message per 0.1 s.

        A report that comes sooner is held back and sent when the next one is due, or by
        ``report.flush()`` at the end of the job, so the last iteration is always sent.
        """
        state = {'last': -math.inf, 'group': None, 'held': None}

        def send(msg):
            self._progress.publish(msg)
            if feedback is not None:
                feedback(msg)
            state['last'], state['held'] = time.monotonic(), None

        def report(p):
            msg = Progress(job_id=job_id, job=job, group=p.group, groups=p.groups,
                           iteration=p.iteration, iterations=p.iterations,
                           evaluations=p.evaluations, best_eta_r=p.best_objective,
                           elapsed_s=p.elapsed_s, remaining_s=p.remaining_s)
            msg.header.stamp = self.get_clock().now().to_msg()
            if time.monotonic() - state['last'] >= PROGRESS_INTERVAL_S or \
                    p.group != state['group']:
                state['group'] = p.group
                send(msg)
            else:
                state['held'] = msg

        def flush():
            if state['held'] is not None:
                send(state['held'])

        report.flush = flush
        return report

    # -- the jobs, shared by services and actions --------------------------------------------
    def _run(self, kind, goal, response, feedback=None, cancel_requested=None,
             slot_taken=False):
        """
        Run one job into ``response`` (error_code, message, result); never raises.

        ``feedback(Progress)`` also gets every progress message (actions);
        ``cancel_requested()`` is polled every iteration and stops the job when true;
        ``slot_taken``: the action goal callback already took the job's slot.
        """
        codes = type(response)
        job_id = uuid.uuid4().hex[:12]
        if not slot_taken:
            try:
                self._take_slot()
            except Busy as err:
                response.error_code, response.message = codes.BUSY, str(err)
                return response
        started = time.monotonic()
        report = self._reporter(job_id, kind, feedback)
        try:
            params, source = self._twin_parameters()
            self._check_goal(kind, goal, params)
            tracker = ProgressTracker(report, cancel_requested=lambda: (
                self._stopping.is_set() or bool(cancel_requested and cancel_requested())))
            if kind == 'optimize':
                response.result = self._optimize(goal, tracker, params)
            else:
                response.result = self._kfold(goal, tracker, params)
            response.result.parameters_fingerprint = params.fingerprint()
            response.error_code = codes.SUCCESS
            response.message = '%s job %s done in %.1f s (twin constants of %s, fingerprint ' \
                '%s)' % (kind, job_id, time.monotonic() - started, source, params.fingerprint())
        except (RequestError, MessageError, ParameterError) as err:
            response.error_code, response.message = codes.INVALID_REQUEST, str(err)
        except MemoryError:
            response.error_code = codes.INVALID_REQUEST
            response.message = '%s job too large to allocate: lower max_job_evaluations or ' \
                'max_grid_steps' % kind
        except Cancelled as err:
            response.error_code, response.message = codes.CANCELLED, str(err)
            if self._stopping.is_set():
                response.message = 'the optimizer node is shutting down: %s' % err
        except Exception as err:  # a request never kills the node
            self.get_logger().error('%s job %s failed: %r' % (kind, job_id, err))
            response.error_code = codes.INTERNAL_ERROR
            response.message = '%s failed: %s' % (kind, err)
        finally:
            report.flush()
            self._release_slot()
        # rclpy ties a severity to its call site: one call per severity
        if response.error_code == codes.SUCCESS:
            self.get_logger().info(response.message)
        else:
            self.get_logger().warning(response.message)
        return response

    def _optimize(self, goal, tracker, params):
        name, cycle = duty_cycle_from_msg(goal.duty_cycle)
        method = resolve_method(goal.method)[0]
        evaluator = make_evaluator(params, self._fixed_fields(goal.fixed, params))
        started = time.monotonic()
        objective = resolve_objective(goal.objective)
        result = run_optimize(evaluator, cycle, method, goal.particles, goal.iterations,
                              goal.budget, goal.seed, tracker, objective)
        return self._result_msg(method, goal.duty_cycle, cycle, evaluator, result.best_values,
                                result.metrics, result.n_evaluations, result.n_iterations,
                                [h.best_objective for h in result.history],
                                time.monotonic() - started, objective)

    def _result_msg(self, method, cycle_msg, cycle, evaluator, values, metrics, evaluations,
                    iterations, history, elapsed_s, objective='eta_r'):
        row = evaluator.design_matrix(values)[0]
        cycle_out = type(cycle_msg)(name=cycle_msg.name, amplitude_m=cycle.amplitude_m,
                                    frequency_hz=cycle.frequency_hz)
        return OptimizationResult(
            method=method, duty_cycle=cycle_out, best_design=design_to_msg(row),
            best_evaluation=evaluation_from_metrics(metrics), evaluations=int(evaluations),
            iterations=int(iterations), best_eta_r_history=[float(h) for h in history],
            elapsed_s=float(elapsed_s), objective=objective,
            parameters_fingerprint=evaluator.parameters_fingerprint())

    def _kfold(self, goal, tracker, params):
        method, _, variant = resolve_method(goal.method, allow_pso=False)
        cycles = self._kfold_cycles(list(goal.cycles))
        evaluator = make_evaluator(params)
        objective = resolve_objective(goal.objective)
        pool_path = self._pool_path(goal, method, variant, cycles, evaluator, params)
        result = run_kfold(evaluator, cycles, method, pool_path, goal.particles, goal.iterations,
                           goal.budget, goal.seed, tracker, objective)
        msg = self._kfold_msg(result, method, cycles, evaluator, objective)
        for group in msg.groups:
            group.parameters_fingerprint = params.fingerprint()
        return msg

    def _kfold_msg(self, result, method, cycles, evaluator, objective='eta_r'):
        from hesa_msgs.msg import DutyCycle
        names = list(cycles)
        groups = []
        feasible = []
        for group in result.groups:
            cycle = cycles[group.learning_cycle]
            groups.append(self._result_msg(
                method, DutyCycle(name=group.learning_cycle), cycle, evaluator,
                group.values, group.learning.metrics, group.n_evaluations, group.n_iterations,
                group.objective_history, 0.0, objective))
            feasible += [group.test(n).feasible for n in names]
        stats = result.statistics.reindex(names)
        choice = result.choice
        chosen = names.index(choice.group)
        return KFoldResult(
            cycle_names=names, groups=groups,
            cross_test_eta_r=[float(v) for v in result.cross_test.reindex(
                index=names, columns=names).to_numpy().ravel()],
            cross_test_c_pk_ns_per_m=[float(v) for v in result.cross_test_c_pk.reindex(
                index=names, columns=names).to_numpy().ravel()],
            cross_test_feasible=feasible,
            testing_mean_eta_r=[float(v) for v in stats['testing_mean_eta_r']],
            testing_std_eta_r=[float(v) for v in stats['testing_std_eta_r']],
            chosen_group=chosen, chosen_design=groups[chosen].best_design,
            choice_rule=choice.rule, memory_pool_path=str(result.path), objective=objective,
            parameters_fingerprint=evaluator.parameters_fingerprint())

    # -- services ------------------------------------------------------------------------------
    def _optimize_service(self, request, response):
        return self._run('optimize', request.goal, response)

    def _kfold_service(self, request, response):
        return self._run('kfold', request.goal, response)

    # -- actions -------------------------------------------------------------------------------
    def _accept_goal(self, kind, goal_request):
        """
        Reject a goal that would be refused, at goal time, and publish why; else take a slot.

        The accepted goal's execute callback runs the job in the slot taken here, so an
        accepted goal is never refused as BUSY afterwards.
        """
        codes = OptimizeAction.Result
        try:
            self._check_goal(kind, goal_request.goal, self._file_params)
            self._take_slot()
        except (RequestError, MessageError, ParameterError) as err:
            return self._reject(kind, goal_request, codes.INVALID_REQUEST, str(err))
        except Busy as err:
            return self._reject(kind, goal_request, codes.BUSY, str(err))
        except Exception as err:  # a goal never kills the node
            return self._reject(kind, goal_request, codes.INTERNAL_ERROR,
                                'goal check failed: %s' % err)
        return GoalResponse.ACCEPT

    def _reject(self, kind, goal_request, code, reason):
        self.get_logger().warning('%s goal rejected: %s' % (kind, reason))
        self._rejections.publish(String(data=json.dumps({
            'action': self.resolve_service_name('~/%s_action' % kind),
            'goal_digest': message_digest(goal_request), 'error_code': int(code),
            'reason': reason})))
        return GoalResponse.REJECT

    def _accept_cancel(self, goal_handle):
        return CancelResponse.ACCEPT

    def _action(self, kind, action_type, goal_handle):
        def feedback(msg):
            goal_handle.publish_feedback(action_type.Feedback(progress=msg))

        result = self._run(kind, goal_handle.request.goal, action_type.Result(), feedback,
                           lambda: goal_handle.is_cancel_requested, slot_taken=True)
        if result.error_code == action_type.Result.SUCCESS:
            goal_handle.succeed()
        elif result.error_code == action_type.Result.CANCELLED and \
                goal_handle.is_cancel_requested:
            goal_handle.canceled()  # only a goal whose client asked may end CANCELED
        else:
            goal_handle.abort()
        return result

    def _optimize_action(self, goal_handle):
        return self._action('optimize', OptimizeAction, goal_handle)

    def _kfold_action(self, goal_handle):
        return self._action('kfold', KFoldAction, goal_handle)


def main(args=None):
    """Entry point of ``optimizer_node``."""
    return run_node(OptimizerNode, args, num_threads=8)


if __name__ == '__main__':
    raise SystemExit(main())
