"""CasADi SX Functions evaluated by numpy, over many problems at once.

A CasADi SX Function is a straight list of scalar instructions (its expression graph,
derivatives included). CasADi's virtual machine runs that list once per problem; for
thousands of problems of one structure it is faster to run it once, each instruction a
numpy operation on an array with one entry per problem. :class:`ArrayFunction` does
that; :class:`BufferFunction` calls the Function itself through CasADi's buffer
interface (no conversion of its inputs and outputs), the quick way for one problem.
Both return dense numpy arrays, one leading axis over problems.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ArrayFunction", "BufferFunction"]


def _unary(ufunc):
    return lambda w, a, b: ufunc(w[a])


def _binary(ufunc):
    return lambda w, a, b: ufunc(w[a], w[b])


def _operations():
    import casadi as ca

    return {
        ca.OP_ASSIGN: lambda w, a, b: w[a],
        ca.OP_ADD: _binary(np.add), ca.OP_SUB: _binary(np.subtract),
        ca.OP_MUL: _binary(np.multiply), ca.OP_DIV: _binary(np.divide),
        ca.OP_NEG: _unary(np.negative), ca.OP_EXP: _unary(np.exp), ca.OP_LOG: _unary(np.log),
        ca.OP_POW: _binary(np.power), ca.OP_CONSTPOW: _binary(np.power),
        ca.OP_SQRT: _unary(np.sqrt), ca.OP_SQ: _unary(np.square),
        ca.OP_TWICE: lambda w, a, b: 2.0 * w[a], ca.OP_INV: _unary(np.reciprocal),
        ca.OP_FABS: _unary(np.abs), ca.OP_LOG1P: _unary(np.log1p),
        ca.OP_EXPM1: _unary(np.expm1), ca.OP_ATAN: _unary(np.arctan),
        ca.OP_FMIN: _binary(np.minimum), ca.OP_FMAX: _binary(np.maximum),
    }


class ArrayFunction:
    """An SX Function run instruction by instruction on numpy arrays.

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
        self.code = []
        for k in range(function.n_instructions()):
            op = function.instruction_id(k)
            inp, out = function.instruction_input(k), function.instruction_output(k)
            if op == ca.OP_INPUT:
                self.code.append(("input", out[0], inp[0], inp[1]))
            elif op == ca.OP_OUTPUT:
                self.code.append(("output", inp[0], out[0], out[1]))
            elif op == ca.OP_CONST:
                self.code.append(("const", out[0], function.instruction_constant(k), None))
            elif op in ops:
                b = inp[1] if len(inp) > 1 else None
                self.code.append((ops[op], out[0], inp[0], b))
            else:
                raise NotImplementedError(f"CasADi operation {op} in {function.name()}")
        self.work = function.sz_w()

    def __call__(self, *args):
        """Outputs for K problems: ``args[i]`` of shape (K, n_i) -> list of (K, rows, cols)."""
        k = args[0].shape[0]
        cols = [np.asarray(a, dtype=float).T for a in args]  # (n_i, K): rows are inputs
        outs = [np.zeros((rows * columns, k)) for rows, columns in self.shapes]
        w = [None] * self.work
        for op, o, a, b in self.code:
            if op == "input":
                w[o] = cols[a][b]
            elif op == "output":
                outs[a][b] = w[o]
            elif op == "const":
                w[o] = a
            else:
                w[o] = op(w, a, b)
        # CasADi stores a matrix column by column: entry (i, j) is nonzero j * rows + i
        return [out.T.reshape(k, columns, rows).transpose(0, 2, 1)
                for out, (rows, columns) in zip(outs, self.shapes)]


class BufferFunction:
    """A Function with dense outputs called through CasADi's buffer interface.

    Parameters
    ----------
    function : casadi.Function
        Inputs and outputs dense (``casadi.densify``).
    """

    def __init__(self, function):
        self.buffer, self.trigger = function.buffer()
        self.shapes = [function.size_out(i) for i in range(function.n_out())]
        self.sizes = [function.nnz_in(i) for i in range(function.n_in())]

    def __call__(self, *args):
        """Outputs for K = 1 problem: ``args[i]`` of shape (1, n_i) -> list of (1, rows, cols)."""
        keep = [np.ascontiguousarray(a, dtype=float).reshape(-1) for a in args]
        for i, a in enumerate(keep):
            self.buffer.set_arg(i, memoryview(a))
        outs = [np.zeros(rows * columns) for rows, columns in self.shapes]
        for i, out in enumerate(outs):
            self.buffer.set_res(i, memoryview(out))
        self.trigger()
        return [out.reshape(columns, rows).T[None] for out, (rows, columns) in
                zip(outs, self.shapes)]
