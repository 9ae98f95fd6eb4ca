"""CasADi SX Functions evaluated by numpy, over many problems at once.

A CasADi SX Function is a straight list of scalar instructions (its expression graph,
derivatives included). CasADi's virtual machine runs that list once per problem; for
thousands of problems of one structure it is faster to run it once, each instruction a
numpy operation on an array with one entry per problem. :class:`ArrayFunction` does
that; :class:`BufferFunction` calls the Function itself through CasADi's buffer
interface (no conversion of its inputs and outputs), the quick way for one problem.
Both return dense numpy arrays, one leading axis over problems. :class:`BufferedCall` is
the buffer interface itself, its buffers one set per thread.
"""

from __future__ import annotations

import threading

import numpy as np

__all__ = ["ArrayFunction", "BufferFunction", "BufferedCall"]


#: problems evaluated together: the work arrays of a block stay within the caches and
#: their memory is bounded, while each instruction's numpy call still covers many problems
_BLOCK = 8192
_INPUT, _OUTPUT, _CONST, _UNARY, _BINARY = range(5)


def _operations():
    """CasADi operation -> (kind, ufunc); x + x for 2 x and a copy for an assignment give
    the same numbers as CasADi (doubling is exact)."""
    import casadi as ca

    unary = {ca.OP_ASSIGN: np.positive, ca.OP_NEG: np.negative, ca.OP_EXP: np.exp,
             ca.OP_LOG: np.log, ca.OP_SQRT: np.sqrt, ca.OP_SQ: np.square,
             ca.OP_INV: np.reciprocal, ca.OP_FABS: np.abs, ca.OP_LOG1P: np.log1p,
             ca.OP_EXPM1: np.expm1, ca.OP_ATAN: np.arctan}
    binary = {ca.OP_ADD: np.add, ca.OP_SUB: np.subtract, ca.OP_MUL: np.multiply,
              ca.OP_DIV: np.divide, ca.OP_POW: np.power, ca.OP_CONSTPOW: np.power,
              ca.OP_FMIN: np.minimum, ca.OP_FMAX: np.maximum}
    return {**{op: (_UNARY, f) for op, f in unary.items()},
            **{op: (_BINARY, f) for op, f in binary.items()}}


class ArrayFunction:
    """An SX Function run instruction by instruction on numpy arrays.

    Each instruction writes into its own row of one preallocated work array (``out=``),
    so no instruction allocates memory; a row is only ever the value of its own work
    slot, never a view another slot shares, so writing it in place is safe.

    Parameters
    ----------
    function : casadi.Function
        An SX Function with dense inputs.

    Raises
    ------
    NotImplementedError
        If the graph holds an operation this evaluator does not know.
    """

    def __init__(self, function):
        import casadi as ca

        ops = _operations()
        self.n_in = function.n_in()
        self.shapes = [function.size_out(i) for i in range(function.n_out())]
        self.code = []  # (kind, ufunc or constant, output slot, first, second operand)
        for k in range(function.n_instructions()):
            op = function.instruction_id(k)
            inp, out = function.instruction_input(k), function.instruction_output(k)
            if op == ca.OP_INPUT:
                self.code.append((_INPUT, None, out[0], inp[0], inp[1]))
            elif op == ca.OP_OUTPUT:
                self.code.append((_OUTPUT, None, inp[0], out[0], out[1]))
            elif op == ca.OP_CONST:
                self.code.append((_CONST, function.instruction_constant(k), out[0], None,
                                  None))
            elif op == ca.OP_TWICE:
                self.code.append((_BINARY, np.add, out[0], inp[0], inp[0]))
            elif op in ops:
                kind, ufunc = ops[op]
                self.code.append((kind, ufunc, out[0], inp[0],
                                  inp[1] if kind == _BINARY else None))
            else:
                raise NotImplementedError(f"CasADi operation {op} in {function.name()}")
        self.work = function.sz_w()

    def __call__(self, *args):
        """Outputs for K problems: ``args[i]`` of shape (K, n_i) -> list of (K, rows, cols)."""
        k = args[0].shape[0]
        cols = [np.asarray(a, dtype=float).T for a in args]  # (n_i, K): rows are inputs
        outs = [np.zeros((rows * columns, k)) for rows, columns in self.shapes]
        work = np.empty((self.work, min(k, _BLOCK)))
        for start in range(0, k, _BLOCK):
            block = slice(start, min(start + _BLOCK, k))
            self._run([c[:, block] for c in cols], [o[:, block] for o in outs],
                      work[:, :block.stop - start])
        # CasADi stores a matrix column by column: entry (i, j) is nonzero j * rows + i;
        # each problem's entries made adjacent in memory, for the stacked linear algebra
        return [np.ascontiguousarray(out.T).reshape(k, columns, rows).transpose(0, 2, 1)
                for out, (rows, columns) in zip(outs, self.shapes)]

    def _run(self, cols, outs, work):
        """The instructions on one block of problems (columns of ``cols`` and ``outs``)."""
        w = [None] * self.work
        for kind, f, o, a, b in self.code:
            if kind == _BINARY:
                w[o] = f(w[a], w[b], out=work[o])
            elif kind == _UNARY:
                w[o] = f(w[a], out=work[o])
            elif kind == _INPUT:
                w[o] = cols[a][b]
            elif kind == _OUTPUT:
                outs[a][b] = w[o]
            else:
                w[o] = f


class BufferedCall:
    """A Function called through CasADi's buffer interface on buffers allocated once per
    thread (threads that shared them would overwrite each other's inputs).

    Each call copies its arguments into this thread's input buffers (a read-only array that
    owns its memory only when it is not the one the buffer was last filled from) and returns
    its output buffers themselves (valid until this thread's next call), as flat arrays of
    nonzeros.
    The Function is served by CasADi's virtual machine until its compiled code is built
    and checked (:class:`recopt.util.native.Compiled`, ``native``); a thread's buffers
    belong to one Function, so they are made anew when the compiled one replaces it.
    """

    def __init__(self, function):
        from recopt.util import native

        self.native = native.Compiled(function)
        self._threads = threading.local()

    @property
    def function(self):
        """The Function called now (the VM's, or its compiled code)."""
        return self.native.function

    def _buffers(self, f):
        own = self._threads.__dict__.get("buffers")
        if own is None or own[0] is not f:
            buffer, trigger = f.buffer()
            inputs = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
            outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
            for i, a in enumerate(inputs):
                buffer.set_arg(i, memoryview(a))
            for i, a in enumerate(outputs):
                buffer.set_res(i, memoryview(a))
            held = [None] * len(inputs)
            own = self._threads.buffers = (f, buffer, trigger, inputs, outputs, held)
        return own

    def __call__(self, *args):
        compiled = self.native
        if compiled.pending:
            compiled.tick(args)
        own = self._threads.__dict__.get("buffers")
        if own is None or own[0] is not compiled.function:
            own = self._buffers(compiled.function)
        _, _, trigger, inputs, outputs, held = own
        for i, a in enumerate(args):
            # an input buffer that holds a read-only array of its own memory already holds
            # its numbers (nothing can have changed them): not copied again
            if a is not held[i]:
                inputs[i][:] = a
                held[i] = a if type(a) is np.ndarray and a.base is None and \
                    not a.flags.writeable else None
        trigger()
        return outputs


class BufferFunction:
    """A Function with dense outputs called through CasADi's buffer interface.

    Parameters
    ----------
    function : casadi.Function
        Inputs and outputs dense (``casadi.densify``).
    """

    def __init__(self, function):
        self.call = BufferedCall(function)
        self.shapes = [function.size_out(i) for i in range(function.n_out())]

    def __call__(self, *args):
        """Outputs for K = 1 problem: ``args[i]`` of shape (1, n_i) -> list of (1, rows, cols)."""
        outs = self.call(*(np.asarray(a, dtype=float).reshape(-1) for a in args))
        return [out.reshape(columns, rows).T[None].copy() for out, (rows, columns) in
                zip(outs, self.shapes)]
