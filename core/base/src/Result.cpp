#include <puppet/base/Result.hpp>

namespace puppet {

const char* name(Errc code) {
    switch (code) {
        case Errc::InvalidArgument:
            return "invalid argument";
        case Errc::ParseError:
            return "parse error";
        case Errc::Corrupt:
            return "corrupt";
        case Errc::Unsupported:
            return "unsupported";
        case Errc::TooLarge:
            return "too large";
        case Errc::NotFound:
            return "not found";
        case Errc::IoError:
            return "i/o error";
        case Errc::NoFigure:
            return "no figure";
        case Errc::BadImage:
            return "bad image";
        case Errc::DeviceError:
            return "device error";
        case Errc::Cancelled:
            return "cancelled";
        case Errc::Internal:
            return "internal error";
    }
    return "unknown";
}

}  // namespace puppet
