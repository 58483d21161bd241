import { NavLink, Outlet, createBrowserRouter, type RouteObject } from 'react-router-dom';
import { NotFoundPage } from './NotFoundPage';
import { PAGES } from './pages';
import { PRODUCT_NAME } from './product';

/** Header, nav built from PAGES, and the current page. */
export function AppLayout() {
  return (
    <div className="app">
      <header className="app__header">
        <NavLink to="/" className="app__brand" end>
          {PRODUCT_NAME}
        </NavLink>
        <nav className="app__nav" aria-label="Main">
          {PAGES.filter((p) => p.label !== null).map((p) => (
            <NavLink key={p.path} to={p.path} end={p.path === '/'} className="app__nav-link">
              {p.label}
            </NavLink>
          ))}
        </nav>
      </header>
      <main className="app__main">
        <Outlet />
      </main>
    </div>
  );
}

export const ROUTES: RouteObject[] = [
  {
    element: <AppLayout />,
    children: [
      ...PAGES.map(({ path, element }) => ({ path, element })),
      { path: '*', element: <NotFoundPage /> },
    ],
  },
];

export function createAppRouter() {
  return createBrowserRouter(ROUTES);
}
