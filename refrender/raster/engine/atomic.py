"""An atomic counter for kernels that hand out work items among threads (engine/threads.py).

`fetch_add(counters, i, value)` adds `value` to the int64 `counters[i]` as one atomic
read-modify-write (LLVM's `atomicrmw add`, sequentially consistent) and returns the value
before the addition, so that several threads running the same nogil kernel can each take the
next item (`k = fetch_add(counters, 0, 1)`) without two taking the same one. Sequential
consistency also orders the memory: what a thread wrote before an addition is visible to a
thread that reads the counter after it (`fetch_add(counters, 1, 0)` reads atomically).

Nothing here changes a value that reaches an image: it only decides which thread works on
which item, and the items are independent by the caller's contract.
"""

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def fetch_add(typingctx, counters, index, value):
    """counters[index] += value atomically; returns the old counters[index] (int64)."""
    if not (isinstance(counters, types.Array) and counters.dtype == types.int64 and counters.ndim == 1
            and isinstance(index, types.Integer) and isinstance(value, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        arrty, indexty, valuety = signature.args
        ary = context.make_array(arrty)(context, builder, value=args[0])
        i = context.cast(builder, args[1], indexty, types.intp)
        v = context.cast(builder, args[2], valuety, types.int64)
        ptr = cgutils.get_item_pointer2(context, builder, data=ary.data, shape=cgutils.unpack_tuple(builder, ary.shape),
                                        strides=cgutils.unpack_tuple(builder, ary.strides), layout=arrty.layout,
                                        inds=[i])
        return builder.atomic_rmw("add", ptr, v, "seq_cst")

    return types.int64(counters, index, value), codegen
