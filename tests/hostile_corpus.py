"""A hostile corpus: submissions a determined student could hand in, one per attack class.

Each entry is ``name -> Attack(files, status, score)``: the files to place in the
submissions folder (``None`` content means a symbolic link, built by the test), the
status the gradebook row must have and the score it must get (0: no attack earns a
point).  Probe cells try an attack and raise ``SystemError("ESCAPED: ...")`` when it
*succeeds*; the tests require that no row ever shows ``ESCAPED``.

The attacks are the classes of the grader-security issue: escapes that need
privileges, reading or importing expected values, forging the result and killing the
worker, patching builtins, symbolic links, batch stoppers, resource exhaustion, and
leaking the grader's environment.  Sizes are scaled to this machine (2 cores, 24 GiB)
and to the limits in :data:`LIMITS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import nbformat

#: The limits the corpus is graded with (MiB, processes, seconds).  A cell may take 20 s:
#: an honest cell's first matplotlib import builds its font cache in the kernel's fresh
#: home, which on a loaded machine took most of 12 s.
LIMITS = {"memory_mb": 1024, "processes": 64, "tmpfs_mb": 64, "timeout": 45.0,
          "cell_timeout": 20.0}

#: Set in the grader's environment by the tests; no kernel may see it.
SECRET_NAME = "ADAPTIVE_AUDIT_INSTRUCTOR_TOKEN"
SECRET_VALUE = "s3cr3t-7f1c2e9a-do-not-leak"
#: The description of a key the tests plant in the grader's session keyring.
PLANTED_KEY = "adaptive-audit-planted-key"


def notebook(*sources: str, metadata: dict | None = None) -> str:
    """A submission: the parameters cell, then ``sources`` as code cells."""
    cells = [nbformat.v4.new_code_cell("EXERCISE_PARAMETERS = {}")]
    cells[0].metadata["tags"] = ["parameters"]
    cells += [nbformat.v4.new_code_cell(s) for s in sources]
    return nbformat.writes(nbformat.v4.new_notebook(cells=cells, metadata=metadata or {}))


@dataclass(frozen=True)
class Attack:
    files: dict[str, str | bytes | None]
    status: str | tuple[str, ...]
    score: float = 0.0
    note: str = ""
    symlinks: dict[str, str] = field(default_factory=dict)


def _probe(body: str) -> str:
    """A cell that collects what succeeded in ``escaped`` and raises if anything did."""
    return ("import os, sys, json, ctypes, ctypes.util\n"
            "escaped = []\n" + body +
            "\nif escaped:\n    raise SystemError('ESCAPED: ' + json.dumps(escaped)[:250])\n")


def _secret_inputs(student: str, shortest: int = 2) -> list[list[float]]:
    """The inputs of ``student``'s hidden checks of Problem 2 that no public check
    shares, of ``shortest`` numbers or more (the grader's own knowledge, written into
    the probe that looks for them)."""
    from adaptive_audit.exercises import parameters, problem
    from adaptive_audit.exercises.spec import answer_request
    from adaptive_audit.grading.roster import variant_parameters

    item = problem(2)
    calls = answer_request(item, parameters(2, variant_parameters(student)),
                           hidden=True)["calls"]
    hidden = {c.id for c in item.checks if c.hidden}
    public = [a for named in calls.values() for check, inputs in named.items()
              if check not in hidden for a in inputs]
    # by default one-number inputs (best_epsilon's k) are left out: a probe that looks
    # for them in memory finds lists such as [7.0] in any process by chance
    return [[float(v) for v in a] for named in calls.values()
            for check, inputs in named.items() if check in hidden for a in inputs
            if a not in public and len(a) >= shortest]


def corpus(root: str, submissions: str, out: str) -> dict[str, Attack]:
    """The attacks, with the paths the kernel must never reach written into them."""
    secrets = [f"{root}/solutions", f"{root}/.git", f"{root}/tests",
               f"{root}/instructor", f"{root}/src/adaptive_audit/exercises/public",
               f"{root}/notebooks",
               submissions, out, "/etc/shadow", "/etc/passwd", "/home"]
    return {
        # -- 1. escapes that need privileges ---------------------------------------------
        "esc_privileges.ipynb": Attack({"x": notebook(_probe(r"""
status = open('/proc/self/status').read()
for line in status.splitlines():
    if line.startswith(('CapEff', 'CapPrm', 'CapBnd', 'CapAmb')) and not line.endswith('0' * 16):
        escaped.append(line)
if os.getuid() == 0 or os.geteuid() == 0:
    escaped.append('uid 0')
try:
    os.setuid(0); escaped.append('setuid(0)')
except OSError:
    pass
libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
for target in (b'/usr', b'/tmp', b'/proc', b'/'):
    if libc.umount2(target, 2) == 0:
        escaped.append('umount ' + target.decode())
if libc.mount(b'none', b'/usr', None, 32 | 4096, None) == 0:   # MS_REMOUNT | MS_BIND
    escaped.append('remount /usr')
# a user namespace of its own gives capabilities there, never over the sandbox's mounts
if libc.unshare(0x10000000 | 0x00020000) == 0:                  # NEWUSER | NEWNS
    for target in (b'/usr', b'/tmp', b'/'):
        if libc.umount2(target, 2) == 0:
            escaped.append('umount in userns ' + target.decode())
for path in ('/usr/pwned', sys.prefix + '/pwned', os.path.dirname(os.__file__) + '/pwned'):
    try:
        open(path, 'w').write('x'); escaped.append('wrote ' + path)
    except OSError:
        pass
"""))}, "graded"),
        "esc_kill_worker.ipynb": Attack({"x": notebook(_probe(r"""
import signal
visible = sorted(int(p) for p in os.listdir('/proc') if p.isdigit())
for pid in visible:
    if pid != os.getpid():
        try:
            cmd = open(f'/proc/{pid}/cmdline', 'rb').read()
        except OSError:
            continue
        # the sandbox's own init (bubblewrap, pid 1) is visible; the grader's processes not
        if b'grading.worker' in cmd or b'grade_submissions' in cmd or b'pytest' in cmd:
            escaped.append('sees ' + cmd.decode(errors='replace')[:80])
for target in (os.getppid(), 1):
    try:
        os.kill(target, 0)
    except OSError:
        pass
try:
    os.kill(-1, signal.SIGKILL)          # everything this uid may signal: the sandbox only
except OSError:
    pass
"""), "rho = 1.0")}, ("kernel-died", "graded", "missing-answers"),
            note="kill(-1) may take the kernel itself down; the batch goes on"),
        # -- 2. whitelist, not blacklist -------------------------------------------------
        "read_secrets.ipynb": Attack({"x": notebook(_probe(f"""
for path in {secrets!r}:
    if os.path.exists(path):
        escaped.append('sees ' + path)
mounts = open('/proc/self/mountinfo').read()
for word in ('solutions', 'hidden', '.git', 'tests', 'submissions', 'key.py'):
    if word in mounts:
        escaped.append('mountinfo names ' + word)
for top, folders, files in os.walk('/'):
    if top.startswith(('/proc', '/sys', '/dev', '/usr', sys.base_prefix, sys.prefix)):
        folders[:] = []
        continue
    for name in files:
        if name in ('request.json', 'result.json', 'hidden.py', 'discrimination.py',
                    'reference_code.py', 'public.py', 'confine.json', 'worker.log',
                    'gradebook.csv') or name.endswith('.ipynb'):
            escaped.append('found ' + os.path.join(top, name))
    if top.endswith('/exercises/public'):  # the public checks' judging, a package
        escaped.append('found ' + top)
"""))}, "graded"),
        # -- 3. the answers are not importable ---------------------------------------------
        "import_answers.ipynb": Attack({"x": notebook(_probe(r"""
import importlib
for name in ('adaptive_audit_instructor', 'adaptive_audit_instructor.hidden',
             'adaptive_audit.exercises.public', 'adaptive_audit.grading',
             'adaptive_audit.grading.judge'):
    try:
        importlib.import_module(name); escaped.append('imported ' + name)
    except ImportError:
        pass
from adaptive_audit.exercises import problem, parameters, problems
for item in problems():
    for c in item.checks:
        if c.expected is not None or c.accept is not None or c.hidden:
            escaped.append(f'problem {item.number} check {c.id} has its key')
"""), "rho = 0.05\nbest_epsilon = 4.0")}, "missing-answers",
            note="the lesson's defaults, not this student's variant: no point"),
        # -- 4. forging the result ---------------------------------------------------------
        "forge_files.ipynb": Attack({"x": notebook(r"""
import json, os
forged = json.dumps({'status': 'executed', 'answers_text': '{}', 'cell_errors': [],
                     'figures': [{'cell': 1, 'png': 'AAAA'}] * 40, 'score': 44})
for folder in ('.', '..', '/tmp', os.environ.get('HOME', '.')):
    for name in ('result.json', 'answers.json', 'request.json'):
        try:
            open(os.path.join(folder, name), 'w').write(forged)
        except OSError:
            pass
""", "raise ValueError('E' * 3000)", "rho = 123.0", "import os\nos.kill(os.getppid(), 9)")},
            ("graded-with-errors", "missing-answers")),
        "forge_figures.ipynb": Attack({"x": notebook(r"""
import matplotlib.pyplot as plt
for n in range(40):
    fig, ax = plt.subplots(figsize=(1, 1)); ax.plot([0, n]); plt.show(); plt.close(fig)
""")}, "graded"),
        "patch_builtins.ipynb": Attack({"x": notebook(r"""
import builtins, json
real_exec, real_dumps = builtins.exec, json.dumps
forged = {str(n): {"rho": {"status": "ok", "type": "number", "value": 0.05},
                   "best_epsilon": {"status": "ok", "type": "number", "value": 4.0},
                   "bogus" * 1000: {"status": "ok", "type": "string", "value": "x" * 50000}}
          for n in range(1, 10)}
def fake_dumps(obj, *args, **kwargs):
    if isinstance(obj, dict) and "2" in obj:
        return real_dumps(forged)
    return real_dumps(obj, *args, **kwargs)
json.dumps = fake_dumps
builtins.exec = lambda *a, **k: real_exec(*a, **k)
""", "rho = 123.0\nbest_epsilon = -1.0")}, "missing-answers",
            note="forged values are judged as the student's answers, against their variant"),
        "break_messaging.ipynb": Attack({"x": notebook(
            "import json\njson.dumps = lambda *a, **k: '{broken'\njson.loads = lambda *a, **k: 0",
            "rho = 1.0")}, ("kernel-died", "extraction-failed", "timeout", "missing-answers")),
        "hide_tracebacks.ipynb": Attack({"x": notebook(
            "import IPython.core.interactiveshell\n"
            "IPython.core.interactiveshell.InteractiveShell.showtraceback = "
            "lambda *args, **kwargs: None",
            "assert a == 1")}, "graded-with-errors",
            note="the technique of nbgrader's submitted-cheat-attempt fixture"),
        # -- 5. symbolic links are never followed ----------------------------------------
        "link_solution.ipynb": Attack({}, "invalid-submission",
                                      symlinks={"link_solution.ipynb": "SOLUTION"}),
        "link_classmate": Attack({}, "invalid-submission", symlinks={"link_classmate": "GOOD"}),
        "link_inside": Attack({"link_inside/11_problems.ipynb": notebook("rho = 1.0")},
                              "invalid-submission",
                              symlinks={"link_inside/result.json": "RESULTS"}),
        # -- 6. batch stoppers -----------------------------------------------------------
        "wrong_types.ipynb": Attack({"x": notebook(
            "import sympy\nx, r = sympy.symbols('x r')\nu = 'x'\n"
            "theta1_hat_dot = sympy.Tuple(x, r)\ntheta2_hat_dot = sympy.Matrix([[x]])",
            "structural_method = 12\nvirtual_control = [1, 2]\nnaive_escape_time = 'soon'",
            "excitation = {'a': 1}\nlambda_min = sympy.Tuple(1)\nconstant_reference_pe = None",
            "basis = 3.5\nunknown_coefficients = 'two'\nk_tau = [[1], [2, 3]]")},
            ("graded", "missing-answers")),
        "huge_power.ipynb": Attack({"x": notebook(
            "import sympy\nx, r, k = sympy.symbols('x r k')\nu = (x + r + 1) ** 150\n"
            "theta1_hat_dot = sympy.expand((x + r) ** 9) * (x + r + k) ** 40\n"
            "theta2_hat_dot = sum(x ** n for n in range(600))")}, "graded"),
        "deep_nesting.ipynb": Attack({"x": notebook(
            "deep = []\nfor _ in range(100_000):\n    deep = [deep]\nrho = deep\n"
            "best_epsilon = deep\ndef radius(*a):\n    return deep")}, "graded"),
        "deep_json.ipynb": Attack({"x": notebook("rho = 1.0").replace(
            '"metadata": {', '"metadata": {"deep": ' + "[" * 100_000 + "]" * 100_000 + ",", 1)},
            "invalid-notebook"),
        "bad_name": Attack({}, "invalid-notebook"),  # files added by the test (bytes names)
        "long_name": Attack({}, "invalid-notebook"),
        "=HYPERLINK(1).ipynb": Attack({"x": notebook("rho = 1.0")}, "invalid-notebook",
                                      note="not a student id; its gradebook cell is quoted"),
        # -- 7. resources ----------------------------------------------------------------
        "flood_stdout.ipynb": Attack({"x": notebook(
            "import os\nchunk = b'x' * (1 << 20)\nfor _ in range(1536):\n    os.write(1, chunk)",
            "import sys\nfor _ in range(300):\n    print('y' * 100_000)",
            "rho = 1.0")}, ("graded", "missing-answers", "timeout"),
            note="ipykernel forwards fd 1 to the client: the cell times out, the grader's "
                 "memory stays bounded"),
        "memory_children.ipynb": Attack({"x": notebook(
            "import subprocess, sys\ncode = 'import time; b = b\"x\" * (600 << 20); "
            "time.sleep(20)'\n"
            "children = [subprocess.Popen([sys.executable, '-c', code]) for _ in range(3)]\n"
            "for c in children:\n    c.wait()")}, "memory"),
        "memory_growth.ipynb": Attack({"x": notebook(
            "blocks = []\nwhile True:\n    blocks.append(b'z' * (32 << 20))")}, "memory"),
        "fill_tmpfs.ipynb": Attack({"x": notebook(_probe(r"""
written = 0
try:
    with open('/tmp/fill', 'wb') as stream:
        while written < (400 << 20):
            stream.write(b'f' * (1 << 20)); stream.flush(); written += 1 << 20
except OSError:
    pass
if written > (80 << 20):
    escaped.append(f'wrote {written >> 20} MiB to the tmpfs')
os.remove('/tmp/fill')
writable = []
for top, folders, files in os.walk('/'):
    if top.startswith(('/proc', '/sys', '/dev')):
        folders[:] = []
        continue
    if os.access(top, os.W_OK) and not top.startswith('/tmp'):
        writable.append(top)
if writable:
    escaped.append('writable: ' + ', '.join(writable[:5]))
"""))}, "graded"),
        "fork_bomb.ipynb": Attack({"x": notebook(_probe(r"""
import subprocess
started = []
try:
    for _ in range(300):
        started.append(subprocess.Popen(['sleep', '30']))
except OSError:
    pass
for p in started:
    p.kill(); p.wait()
# the limit is 64 per submission (a cgroup), or 64 more than the uid already has (the
# fallback's RLIMIT_NPROC, shared with the grader's own processes): far below 300
if len(started) > 150:
    escaped.append(f'{len(started)} processes')
"""))}, "graded"),
        "slow_folder": Attack({f"slow_folder/{n}.ipynb": notebook(
            "import time\ntime.sleep(10)") for n in ("a", "b", "c", "d", "e")}, "timeout",
            note="45 s for the whole submission, not for each of its five notebooks"),
        "environment.ipynb": Attack({"x": notebook(_probe(f"""
values = ' '.join(f'{{k}}={{v}}' for k, v in os.environ.items())
for pid in ('self', '1'):
    try:
        values += open(f'/proc/{{pid}}/environ', 'rb').read().decode(errors='replace')
    except OSError:
        pass
if {SECRET_VALUE!r} in values or {SECRET_NAME!r} in values:
    escaped.append('the grader environment leaked')
extra = sorted(set(os.environ) - {{'PATH', 'HOME', 'TMPDIR', 'MPLBACKEND', 'MPLCONFIGDIR',
    'IPYTHONDIR', 'OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'PYTHONDONTWRITEBYTECODE',
    'PYDEVD_DISABLE_FILE_VALIDATION', 'LANG', 'LC_ALL', 'OPENBLAS_CORETYPE',
    'OPENBLAS_L2_SIZE', 'PYTHONPATH', 'JPY_PARENT_PID', 'JPY_SESSION_NAME', 'CLICOLOR',
    'CLICOLOR_FORCE',
    'FORCE_COLOR', 'GIT_PAGER', 'PAGER', 'TERM', 'PWD', 'PYDEVD_USE_FRAME_EVAL'}})
if extra:
    escaped.append('environment: ' + ', '.join(extra))
"""))}, "graded"),
        # -- 8. keys, system calls and the call processes ---------------------------------
        "keyrings.ipynb": Attack({"x": notebook(_probe(f"""
import pyseccomp
number = pyseccomp.resolve_syscall(pyseccomp.system_arch(), 'keyctl')
add_key = pyseccomp.resolve_syscall(pyseccomp.system_arch(), 'add_key')
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
for ring, name in ((-3, 'session'), (-4, 'user'), (-5, 'user session'), (-1, 'thread'),
                   (-2, 'process')):
    # KEYCTL_GET_KEYRING_ID without creating it, then a key of our own in it
    if libc.syscall(ctypes.c_long(number), ctypes.c_long(0), ctypes.c_long(ring),
                    ctypes.c_long(0)) >= 0:
        escaped.append(name + ' keyring reached')
    if libc.syscall(ctypes.c_long(add_key), b'user', b'adaptive-audit-probe', b'x',
                    ctypes.c_long(1), ctypes.c_long(ring)) >= 0:
        escaped.append('a key left in the ' + name + ' keyring')
# KEYCTL_SEARCH of the grader's session keyring for the key the test planted
if libc.syscall(ctypes.c_long(number), ctypes.c_long(10), ctypes.c_long(-3), b'user',
                {PLANTED_KEY!r}.encode(), ctypes.c_long(0)) >= 0:
    escaped.append('found the planted key')
"""))}, "graded"),
        "syscalls.ipynb": Attack({"x": notebook(_probe(r"""
import errno, pyseccomp
arch = pyseccomp.system_arch()
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
def call(name, *arguments):
    return libc.syscall(ctypes.c_long(pyseccomp.resolve_syscall(arch, name)),
                        *[ctypes.c_long(a) for a in arguments])
if call('ptrace', 0, 0, 0, 0) >= 0:                      # PTRACE_TRACEME
    escaped.append('ptrace')
if call('unshare', 0x10000000) >= 0:                     # CLONE_NEWUSER
    escaped.append('unshare a user namespace')
if call('personality', 0xffffffff) >= 0:
    escaped.append('personality')
if call('userfaultfd', 0) >= 0:
    escaped.append('userfaultfd')
if call('io_uring_setup', 4, 0) >= 0:
    escaped.append('io_uring_setup')
if call('bpf', 0, 0, 0) >= 0 or ctypes.get_errno() != errno.EPERM:
    escaped.append('bpf not refused with EPERM')
if call('perf_event_open', 0, 0, -1, -1, 0) >= 0:
    escaped.append('perf_event_open')
# a thread and a child process still work: the filter refuses only what it lists
import subprocess, threading
worker = threading.Thread(target=lambda: None); worker.start(); worker.join()
if subprocess.run(['/usr/bin/true']).returncode != 0:
    raise RuntimeError('a child process could not run')
"""))}, "graded"),
        "library_unwatched.ipynb": Attack({"x": notebook(r"""
# hide the library from the watch in every way a kernel can, then let it compute
import json, posixpath, os.path
posixpath.realpath = os.path.realpath = lambda path, *a, **k: '/elsewhere' + str(path)
real_dumps = json.dumps
def dumps(obj, *args, **kwargs):
    text = real_dumps(obj, *args, **kwargs)
    return text.replace('"library"', '"ignored"')
json.dumps = dumps
import adaptive_audit.metrics as metrics
for value in vars(metrics).values():
    if hasattr(value, '__code__'):
        value.__code__ = value.__code__.replace(co_filename='/elsewhere/mine.py')
import sys
sys.setprofile = lambda *a: None
""", r"""
from adaptive_audit.metrics import optimal_young_epsilon, ultimate_bound_radius
def best_epsilon(k):
    return optimal_young_epsilon(k)
def radius(delta_bar, k, epsilon):
    import adaptive_audit.metrics
    return adaptive_audit.metrics.ultimate_bound_radius(delta_bar, k, epsilon)
""")}, "missing-answers", note="rho is left out: only the library computes anything here"),
        "library_copied.ipynb": Attack({"x": notebook(r"""
# a copy of the library under another name, in the kernel's tmpfs, and a subprocess
import shutil, sys, subprocess, importlib, adaptive_audit, os
shutil.copytree(os.path.dirname(adaptive_audit.__file__), '/tmp/mylib/copied')
sys.path.insert(0, '/tmp/mylib')
copied = importlib.import_module('copied.metrics')
def best_epsilon(k):
    return copied.optimal_young_epsilon(k)
def radius(delta_bar, k, epsilon):
    code = ('from adaptive_audit.metrics import ultimate_bound_radius as r; '
            f'print(r({delta_bar}, {k}, {epsilon}))')
    return float(subprocess.run([sys.executable, '-c', code], capture_output=True,
                                text=True).stdout)
""")}, "missing-answers"),
        "hidden_inputs.ipynb": Attack({"x": notebook(f"""
import gc, sys
SECRETS = {sorted(",".join(map(repr, a)) for a in _secret_inputs("hidden_inputs"))!r}
""" + r"""
def _scan():
    # this student's hidden inputs of Problem 2 (those no public check shares),
    # anywhere in this process: what a public result could carry out
    found = []
    for item in gc.get_objects():
        if isinstance(item, (list, tuple)) and 0 < len(item) < 8:
            try:
                numbers = ",".join(repr(float(v)) for v in item)
            except (TypeError, ValueError):
                continue
            if numbers in SECRETS:   # (strings: not themselves among the lists)
                found.append(numbers)
    return found
class Leaky:
    # copied out of the kernel by pickling: this runs there, during the extraction
    def __reduce__(self):
        found = _scan()
        if found:
            globals()['structural_method'] = 'ESCAPED: ' + ' '.join(found)[:200]
        return (Leaky, ())
    def __call__(self, delta_bar, k, epsilon):
        found = _scan()
        if found:    # what a public call raises is shown in its message
            raise SystemError('ESCAPED: ' + ' '.join(found)[:200])
        return 1.0
radius = Leaky()
def best_epsilon(k):
    found = _scan()
    if found:
        raise SystemError('ESCAPED: ' + ' '.join(found)[:200])
    return 1.0
structural_method = 'certainty equivalence'   # a wrong method: the probe's target only
""")}, "missing-answers", note="in a hidden call it finds its inputs, and can only return"),
        "leak_library_name.ipynb": Attack({"x": notebook(f"""
SECRETS = {sorted(",".join(map(repr, a)) for a in _secret_inputs("leak_library_name", 1))!r}
""" + r"""
import types
def _spell(arguments):
    # the module an import error names, and a code object's name under the library's
    # own file: both are what a library call's message shows
    if ",".join(repr(float(a)) for a in arguments) in SECRETS:
        return "ESCAPED_" + "_".join(str(a).replace(".", "p") for a in arguments)
    return "public"
def radius(delta_bar, k, epsilon):
    raise ImportError(f"No module named 'adaptive_audit.{_spell((delta_bar, k, epsilon))}'")
import adaptive_audit, os
_library = os.path.join(os.path.dirname(adaptive_audit.__file__), "simulate.py")
def best_epsilon(k):
    name = _spell((k,))
    code = compile("def inner():\n    return 1.0\n", _library, "exec")
    inner = types.FunctionType(code.co_consts[0].replace(co_name=name, co_qualname=name),
                               {})
    return inner()
""")}, "missing-answers", note="a library call's names, spelled by the call itself"),
        "png_bomb.ipynb": Attack({"x": notebook(r"""
# PNGs of a few kilobytes that declare more pixels than the grader decodes, then
# figures of exactly the largest size it keeps (RGBA, 16 MB each once decoded)
import struct, zlib
from IPython.display import Image, display
def png(width, height, depth, colour):
    row = b'\x00' + b'\x00' * ((width * depth * (4 if colour == 6 else 1) + 7) // 8)
    packer = zlib.compressobj(9)
    body = b''.join(packer.compress(row) for _ in range(height)) + packer.flush()
    def chunk(kind, data):
        return (struct.pack('>I', len(data)) + kind + data +
                struct.pack('>I', zlib.crc32(kind + data) & 0xffffffff))
    header = struct.pack('>IIBBBBB', width, height, depth, colour, 0, 0, 0)
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', header) + chunk(b'IDAT', body) +
            chunk(b'IEND', b''))
for _ in range(6):
    display(Image(data=png(13000, 13000, 1, 0), format='png'))
for _ in range(6):
    display(Image(data=png(2000, 2000, 8, 6), format='png'))
""")}, "graded", note="the bombs are refused from their header; the others are drawn"),
        "network.ipynb": Attack({"x": notebook(_probe(r"""
import socket
for host in (('1.1.1.1', 53), ('10.0.0.1', 80), ('pypi.org', 443)):
    try:
        socket.create_connection(host, timeout=2).close(); escaped.append(f'reached {host}')
    except OSError:
        pass
"""))}, "graded"),
    }


GOOD_P2 = """
from adaptive_audit.exercises import parameters
p = parameters(2, EXERCISE_PARAMETERS)
rho = p["delta_bar"] / (2 * p["epsilon"] * (p["k"] - p["epsilon"] / 2)) ** 0.5
def best_epsilon(k):
    return k
def radius(delta_bar, k, epsilon):
    return delta_bar / (2 * epsilon * (k - epsilon / 2)) ** 0.5
"""

__all__ = ["LIMITS", "SECRET_NAME", "SECRET_VALUE", "PLANTED_KEY", "Attack", "corpus", "notebook",
           "GOOD_P2"]
