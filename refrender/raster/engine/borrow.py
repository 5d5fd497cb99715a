"""numba arrays without a reference count, for the pipeline's hot loops.

numba counts references to every array it moves between variables and functions, with
atomic increments and decrements. Where LLVM cannot prove a pair redundant (a shader whose
control flow joins after an inlined texture lookup, say) that is two atomic operations per
fragment on the same cache line, which cost more than the shading itself and make threads
that share the array stall each other. An array whose meminfo is NULL has no count: numba's
NRT_incref / NRT_decref return at once. Two ways to make one:

- `borrowed(a)`: `a` itself (same data, shape, strides) with meminfo NULL, or a tuple of
  arrays with each borrowed. The caller keeps `a` alive for as long as the borrowed array is
  used (a kernel's arguments are alive for the whole call; a local array needs
  `keep_alive(a)` after the last use). Views of a borrowed array are borrowed too;
- `array_at(address, kind, shape)`: a C-contiguous array of `kind`'s dtype over the memory at
  an integer address (what numba.carray does from a pointer). Texture handles use it
  (sampling.TextureHandle); the Python handle object keeps the memory alive.

Nothing here changes a value: they only decide who frees the memory.
"""

from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic


def _borrow_one(context, builder, arrty, value):
    ary = context.make_array(arrty)(context, builder, value=value)
    ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
    ary.parent = cgutils.get_null_value(ary.parent.type)
    return ary._getvalue()


@intrinsic
def borrowed(typingctx, arr):
    """`arr` with meminfo NULL: not reference-counted, not freed through this value. `arr` is
    an array or a tuple of arrays (each element borrowed)."""
    if isinstance(arr, types.Array):
        def codegen(context, builder, signature, args):
            return _borrow_one(context, builder, arr, args[0])

        return arr(arr), codegen
    if isinstance(arr, types.BaseTuple) and all(isinstance(t, types.Array) for t in arr):
        def codegen_tuple(context, builder, signature, args):
            value = args[0]
            for n, t in enumerate(arr):
                value = builder.insert_value(value, _borrow_one(context, builder, t, builder.extract_value(value, n)), n)
            return value

        return arr(arr), codegen_tuple
    return None


@njit(cache=True)
def keep_alive(*arrays):
    """Does nothing; calling it after the last use of borrowed views keeps their owners alive
    until then (numba frees a variable's array after that variable's last use)."""
    return len(arrays)


@intrinsic
def array_at(typingctx, address, kind, shape):
    """A read-only C-contiguous array of `kind`'s dtype and `shape` (a tuple of integers) over the
    memory at `address` (an integer), with meminfo NULL."""
    if not isinstance(shape, types.BaseTuple) or not isinstance(kind, (types.Integer, types.Float)):
        return None
    dtype = kind
    arrty = types.Array(dtype, len(shape), "C", readonly=True)

    def codegen(context, builder, signature, args):
        address_v, _, shape_v = args
        ary = context.make_array(arrty)(context, builder)
        itemsize = context.get_abi_sizeof(context.get_data_type(dtype))
        intp = context.get_value_type(types.intp)
        dims = [builder.extract_value(shape_v, d) for d in range(len(shape))]
        strides = []
        stride = intp(itemsize)
        for d in reversed(dims):
            strides.insert(0, stride)
            stride = builder.mul(stride, d)
        data = builder.inttoptr(address_v, context.get_data_type(dtype).as_pointer())
        context.populate_array(ary, data=data, shape=dims, strides=strides, itemsize=intp(itemsize), meminfo=None)
        return ary._getvalue()

    return arrty(address, kind, shape), codegen
